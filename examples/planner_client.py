"""Plan the tray task with an akg service and, if asked, execute it on the simulated PR2,
following the execution as it runs.

The plan is made from the learned predictions at a trust level: which objects go on the
tray, how (placed, stacked, inserted), in which order, each step with the predictions it
relies on, and the objects left out with the reason. The PDDL is saved next to the
script's output directory so any PDDL planner can be run on it.

Run against a running service (``make run``) after the pools were generated (``POST
/hypotheses/generate``); executing needs a key with the ``write`` scope (``make run``
prints the local admin key):

    AKG_API_KEY=akg_... .venv/bin/python examples/planner_client.py --environment breakfast \
        --trust 0.5 --execute --out var/plans
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import httpx2 as httpx


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--environment", default="breakfast")
    parser.add_argument("--trust", type=float, default=0.5)
    parser.add_argument("--planner", default="fast-downward")
    parser.add_argument("--slots", type=int, default=None,
                        help="free slots of the tray (derived from its room if absent)")
    parser.add_argument("--execute", action="store_true", help="run it on the simulated PR2")
    parser.add_argument("--timeout", type=float, default=900, help="for the execution (s)")
    parser.add_argument("--out", type=Path, default=None, help="write the PDDL files here")
    parser.add_argument("--url", default=os.environ.get("AKG_URL", "http://127.0.0.1:8000"))
    parser.add_argument("--key", default=os.environ.get("AKG_API_KEY"),
                        help="API key (default: AKG_API_KEY)")
    args = parser.parse_args(argv)
    headers = {"Authorization": f"Bearer {args.key}"} if args.key else {}
    with httpx.Client(base_url=args.url, timeout=120, headers=headers) as api:
        try:
            return _plan(api, args)
        except httpx.HTTPStatusError as error:   # problem+json: what and which field
            body = error.response.json() if error.response.content else {}
            print(f"error {error.response.status_code}: {body.get('detail', error)}"
                  f"{' (' + body['field'] + ')' if body.get('field') else ''}", file=sys.stderr)
            return 1


def _plan(api: httpx.Client, args: argparse.Namespace) -> int:
    body = {"environment": args.environment, "trust": args.trust, "planner": args.planner}
    if args.slots is not None:
        body["slots"] = args.slots
    response = api.post("/plans", json=body)
    response.raise_for_status()
    plan = response.json()
    print(f"plan {plan['id']}: {plan['status']} in {plan['seconds']:.2f} s "
          f"({'validated' if plan['validated'] else 'not validated'})")
    for step in plan["steps"]:
        target = step["affected"] or (f"slot {step['slot']}" if step["slot"] is not None else "")
        print(f"  {step['index']:>2}. {step['action']:<6} {step['tool']:<22} {target}")
    for left in plan["left_out"]:
        print(f"  left out: {left['object']}: {left['reason']}")
    for reason in plan.get("reasons", []):
        print(f"  why: {reason}")
    if args.out is not None:
        pddl = api.get(f"/plans/{plan['id']}/pddl")
        pddl.raise_for_status()
        args.out.mkdir(parents=True, exist_ok=True)
        texts = pddl.json()
        for kind in ("domain", "problem"):
            (args.out / f"plan-{plan['id']}-{kind}.pddl").write_text(texts[kind])
        print(f"PDDL written to {args.out}")
    if plan["status"] != "solved":
        return 1
    if not args.execute:
        return 0
    response = api.post(f"/plans/{plan['id']}/execute", json={})
    response.raise_for_status()
    deadline, shown = time.monotonic() + args.timeout, 0
    while True:
        state = api.get(f"/plans/{plan['id']}").json()
        steps = (state.get("trace") or {}).get("steps", [])
        for step in steps[shown:]:
            print(f"  executed {step['action']} {step['tool']}: "
                  f"{'ok' if step['success'] else 'failed: ' + str(step.get('reason'))}")
        shown = len(steps)
        if state["execution_status"] not in ("queued", "running"):
            break
        if time.monotonic() > deadline:
            print("error: the execution did not finish in time", file=sys.stderr)
            return 1
        time.sleep(1.0)
    trace = state["trace"]
    print(f"execution {state['execution_status']}: on the tray {', '.join(trace['on_tray'])}"
          f" ({len(trace['replans'])} replans)")
    return 0 if state["execution_status"] == "done" else 1


if __name__ == "__main__":
    sys.exit(main())
