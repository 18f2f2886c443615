"""A robot process: claim experiments from an akg service, run them on the simulated PR2,
post the outcomes.

Several of these, on as many machines, against one PostgreSQL-backed service are how
experimentation scales past one machine: each claim is a lease (another robot never gets
the same experiment while it runs), and each outcome is posted with an Idempotency-Key,
so a retry after a lost response never counts twice. The service is reached over its
REST API only; the simulator (``sim``) is this robot's body.

Run against a running service (``make run``) after ``POST /hypotheses/generate``, with a
key (``--key`` or ``AKG_API_KEY``): a robot key (``akg keys create pr2-robot --scope robot
--actor pr2``) claims and posts outcomes as its actor only; ``--propose`` also needs the
``write`` scope (``make run`` prints the local admin key):

    AKG_API_KEY=akg_... .venv/bin/python examples/robot_client.py --environment toy \
        --actor pr2 --max 5 --propose
"""

from __future__ import annotations

import argparse
import os
import sys
import uuid
from pathlib import Path

import httpx2 as httpx

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--environment", default="toy")
    parser.add_argument("--actor", default="pr2")
    parser.add_argument("--max", type=int, default=5, help="experiments to run, at most")
    parser.add_argument("--propose", action="store_true",
                        help="ask the service for the best experiment when none is open")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--key", default=os.environ.get("AKG_API_KEY"),
                        help="API key (default: AKG_API_KEY)")
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except httpx.HTTPStatusError as error:  # the service's problem+json says what and why
        body = error.response.json() if error.response.content else {}
        print(f"error {error.response.status_code}: {body.get('detail', error)}"
              f"{' (' + body['field'] + ')' if body.get('field') else ''}", file=sys.stderr)
        return 1


def _run(args: argparse.Namespace) -> int:

    from sim.bodies import spec_of       # this robot's body: the simulated PR2
    from sim.primitives import attempt

    headers = {"Authorization": f"Bearer {args.key}"} if args.key else {}
    with httpx.Client(base_url=args.url, timeout=60, headers=headers) as api:
        objects = {o["id"]: o for o in api.get("/objects", params={
            "environment": args.environment, "limit": 1000}).raise_for_status().json()["items"]}
        done = 0
        while done < args.max:
            claim = api.post("/experiments/next", json={
                "actor": args.actor, "environment": args.environment, "ttl_seconds": 300},
                headers={"Idempotency-Key": f"claim-{uuid.uuid4()}"})
            if claim.status_code == 204:
                if not args.propose:
                    print("no open experiment")
                    break
                api.post("/experiments/select", json={
                    "environment": args.environment, "k": 1}).raise_for_status()
                continue
            experiment = claim.raise_for_status().json()
            tool = objects[experiment["tool_id"]]
            affected = objects.get(experiment["affected_id"])
            result = attempt(experiment["affordance"],
                             spec_of(tool["name"], tool["properties"], tool["attributes"]),
                             spec_of(affected["name"], affected["properties"],
                                     affected["attributes"]) if affected else None,
                             seed=args.seed * 100_003 + experiment["id"])
            effects = {"executor": "sim", "reason": result.reason, **{
                k: result.effects[k] for k in ("grasp", "failure", "load_kg")}}
            outcome = api.post(f"/experiments/{experiment['id']}/outcome",
                               json={"actor": args.actor, "success": result.success,
                                     "effects": effects},
                               headers={"Idempotency-Key": f"{args.actor}-{experiment['id']}"})
            outcome.raise_for_status()
            done += 1
            pools = ", ".join(f"{p['pool']} {p['size']}" for p in outcome.json()["pools"])
            print(f"experiment {experiment['id']}: {experiment['affordance']} "
                  f"{tool['name']}{' → ' + affected['name'] if affected else ''}: "
                  f"{'success' if result.success else 'failure'} ({result.reason}); {pools}")
    print(f"{done} experiments run by {args.actor}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
