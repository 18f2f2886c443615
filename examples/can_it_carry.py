"""Ask an akg service whether the robot can carry an object it has never seen, and why.

The object is given by its property values (nothing is stored) and, optionally, its
measured dimensions and mass: the service then derives what they decide for the PR2
(``size``, ``height``, ``weight``; ``base`` and ``top`` follow the shape) and refuses a
given value that contradicts them, saying the rule. It votes the learned models of
``carry`` on it and answers the certainty, the label at the threshold, and the
explanation (which models say yes, which property rules it out). Any other category left
out takes the schema's first value; ``--list`` prints the schema.

Run against a running service (``make run``) whose pools were generated and, better,
refined by experiments:

    .venv/bin/python examples/can_it_carry.py --name "Tin can" size=small weight=light \
        material=metal shape=cylinder
    .venv/bin/python examples/can_it_carry.py --name "Jam jar" --dimensions 0.08 0.08 0.12 \
        --mass 0.45 material=glass shape=cylinder
"""

from __future__ import annotations

import argparse
import os
import sys

import httpx2 as httpx


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("values", nargs="*", help="category=value, e.g. weight=light")
    parser.add_argument("--name", default="new object")
    parser.add_argument("--affordance", default="carry")
    parser.add_argument("--threshold", type=float, default=None)
    parser.add_argument("--dimensions", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="bounding box in metres, z up: size and height are derived")
    parser.add_argument("--mass", type=float, help="kilograms: weight is derived")
    parser.add_argument("--list", action="store_true", help="print the schema and stop")
    parser.add_argument("--url", default=os.environ.get("AKG_URL", "http://127.0.0.1:8000"))
    parser.add_argument("--key", default=os.environ.get("AKG_API_KEY"),
                        help="API key (default: AKG_API_KEY; reading needs none by default)")
    args = parser.parse_args(argv)
    headers = {"Authorization": f"Bearer {args.key}"} if args.key else {}
    with httpx.Client(base_url=args.url, timeout=60, headers=headers) as api:
        try:
            return _ask(api, args)
        except httpx.HTTPStatusError as error:   # problem+json: what and which field
            body = error.response.json() if error.response.content else {}
            print(f"error {error.response.status_code}: {body.get('detail', error)}"
                  f"{' (' + body['field'] + ')' if body.get('field') else ''}", file=sys.stderr)
            return 1


def _ask(api: httpx.Client, args: argparse.Namespace) -> int:
    response = api.get("/property-categories")
    response.raise_for_status()
    schema = {c["name"]: [v["name"] for v in c["values"]] for c in response.json()}
    if args.list:
        for category, values in schema.items():
            print(f"{category:<12} {', '.join(values)}")
        return 0
    given = {}
    for item in args.values:
        category, sep, value = item.partition("=")
        if not sep:
            print(f"error: {item!r} is not category=value", file=sys.stderr)
            return 2
        given[category] = value
    # Categories left out take the schema's first value, except those the service derives:
    # base and top from the shape, size and height from the dimensions, weight from the mass.
    attributes = {}
    derived = {"base", "top"}
    if args.dimensions:
        attributes["dimensions_m"] = args.dimensions
        derived |= {"size", "height"}
    if args.mass is not None:
        attributes["mass_kg"] = args.mass
        derived.add("weight")
    properties = {c: given.get(c, values[0]) for c, values in schema.items()
                  if c in given or c not in derived}
    body = {"objects": [{"name": args.name, "properties": properties,
                         "attributes": attributes}],
            "affordances": [args.affordance]}
    if args.threshold is not None:
        body["threshold"] = args.threshold
    response = api.post("/predictions", json=body)
    response.raise_for_status()
    answer = response.json()
    prediction = answer["affordances"][0]["objects"][0]
    verdict = "yes" if prediction["affords"] else "no"
    print(f"Can the robot {args.affordance} {args.name}? {verdict} "
          f"(certainty {prediction['certainty']:.2f}, threshold {answer['threshold']:.2f})")
    print(f"  as asked: {', '.join(f'{c}={v}' for c, v in properties.items())}")
    print(f"  why: {prediction['explanation']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
