"""``akg equivalence-trials``: run one of paper 000's experiments on the simulated PR2 and
store every trial as an Action (with its measured effects) through the public API, so
that ``POST /equivalences`` and ``POST /networks`` learn from them like from any robot's
record. ``akg grasp-trials``: grasp an environment's objects from sampled approach
directions (paper 004) and store each trial as a ``grasp`` action with its approach, so
that ``GET /objects/{id}/grasp-density`` and executions with ``grasps: learned`` learn
from them.

What the trials need is made when missing, by name: the environment (``equivalence``
by default), its objects (the toy boxes with their property values and dimensions),
the actions as affordances (push, pull, move_aside, poke, side_push) and the actors.
Each trial's action has the external id ``<experiment>-s<seed>-<n>``: a rerun with the
same seed stores nothing twice.
"""

from __future__ import annotations

from typing import Annotated, Optional

import typer
from rich.console import Console

from app import cli_http
from graph.names import name_key
from app.cli_http import AS_JSON, DEFAULT_URL, URL, _emit, _table, console

__all__ = ["register"]

#: Progress goes to standard error: standard output is the table, or the JSON.
progress = Console(stderr=True)

#: The toy boxes' property values (the bundled schema's categories); size, weight and
#: height are derived by the service from the attributes (an 8 cm, 0.2 kg box).
BOX = {"material": "plastic", "rigidity": "hard", "concavity": "none", "surface": "medium",
       "shape": "cube"}
COLOURS = {"toy": "blue", "orange-toy": "orange"}
ACTORS = {"pr2": ("robot", "pr2-right-arm"), "pr2-left": ("robot", "pr2-left-arm-no-gripper"),
          "human-teleop": ("human", "pr2-right-arm")}
DESCRIPTIONS = {
    "push": "Push forward at constant velocity, gripper open (paper 000).",
    "pull": "Grasp and draw towards the robot at constant velocity (paper 000).",
    "move_aside": "Grasp, lift a little, move sideways, set down (paper 000).",
    "poke": "Forward with constant acceleration, no grasp (paper 000).",
    "side_push": "Sideways at constant velocity, no grasp (paper 000).",
}


def _one(url: str, path: str, name: str) -> dict | None:
    items = cli_http._call(url, "GET", path, params={"name": name, "limit": 1})["items"]
    return items[0] if items else None


def _ensure(url: str, path: str, name: str, body: dict) -> dict:
    return _one(url, path, name) or cli_http._call(url, "POST", path,
                                                   json={"name": name, **body})


def _store_once(url: str, external: str, body: dict) -> bool:
    """POST the action unless one with this external id is stored; whether it was."""
    seen = cli_http._call(url, "GET", "/actions", params={"external_id": external, "limit": 1})
    if seen["total"]:
        return False
    cli_http._call(url, "POST", "/actions", json={**body, "external_id": external})
    return True


def register(cli: typer.Typer) -> None:
    @cli.command("equivalence-trials")
    def equivalence_trials(
        experiment: Annotated[str, typer.Argument(help="uncover, colours or push_pull.")],
        trials: Annotated[Optional[int], typer.Option(
            help="Trials per actor-action-object (default: the paper's).")] = None,
        seed: int = 0,
        environment: Annotated[str, typer.Option()] = "equivalence",
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Run a paper-000 experiment on the simulated PR2 and store its trials."""
        from sim.equivalence_trials import EXPERIMENTS, TOY, run

        if experiment not in EXPERIMENTS:
            console.print(f"[red]error:[/red] experiment is one of {', '.join(EXPERIMENTS)}")
            raise typer.Exit(2)
        env = _ensure(url, "/environments", environment,
                      {"description": "Paper 000's equivalence experiments"})
        objects = {}
        for name, colour in COLOURS.items():
            objects[name] = _one(url, f"/objects?environment={environment}", name) or (
                cli_http._call(url, "POST", "/objects", json={
                    "name": name, "environment_id": env["id"],
                    "properties": {**BOX, "color": colour},
                    "attributes": {"dimensions_m": list(TOY.dimensions),
                                   "mass_kg": TOY.mass}}))
        affordances = {a: _ensure(url, "/affordances", a,
                                  {"roles": ["tool"], "description": DESCRIPTIONS[a]})
                       for a in DESCRIPTIONS}
        actors = {a: _ensure(url, "/actors", a, {"kind": k, "embodiment": e})
                  for a, (k, e) in ACTORS.items()}
        records = run(experiment, trials=trials, seed=seed,
                      progress=lambda i, n: progress.print(f"trial {i}/{n}", end="\r"))
        stored = 0
        for n, r in enumerate(records):
            effects = {**r.effects, **{k: v for k, v in r.features.items()
                                       if k == "object_x_start"}}
            stored += _store_once(url, f"{experiment}-s{seed}-{n}", {
                "affordance_id": affordances[r.action]["id"], "actor_id": actors[r.actor]["id"],
                "tool_id": objects[r.object]["id"], "source": "experiment",
                "success": not r.effects.get("failed", False), "effects": effects})
        summary = {"experiment": experiment, "environment": environment,
                   "trials": len(records), "stored": stored}
        _emit(as_json, summary, lambda d: (
            _table("trials", [d], ["experiment", "environment", "trials", "stored"]),
            console.print(f"next: akg equivalences --environment {environment} "
                          f"--variable {EXPERIMENTS[experiment].effect.variable} ...")))

    @cli.command("grasp-trials")
    def grasp_trials(
        environment: Annotated[str, typer.Argument(help="Whose objects to grasp.")],
        trials: Annotated[int, typer.Option(min=1, max=200,
                                            help="Grasps per object, each from one approach.")] = 16,
        seed: int = 0,
        objects: Annotated[Optional[list[str]], typer.Option(
            "--object", help="Only these objects (repeatable).")] = None,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Grasp objects on the simulated PR2 from approaches drawn within 60 degrees of
        straight down and store each trial (its approach, whether it carried)."""
        from sim.bodies import spec_of
        from sim.grasp_trials import MAX_TILT, explore

        listed = cli_http._call(url, "GET", "/objects",
                                params={"environment": environment, "limit": 1000})["items"]
        wanted = {name_key(n): n for n in objects or ()}
        chosen = [o for o in listed if name_key(o["name"]) != "tray" and (
            not wanted or name_key(o["name"]) in wanted)]
        missing = sorted(n for k, n in wanted.items()
                         if k not in {name_key(o["name"]) for o in chosen})
        if missing or not chosen:
            console.print(f"[red]error:[/red] {environment} has no object "
                          f"{', '.join(missing) or 'to grasp'}")
            raise typer.Exit(2)
        grasp = _ensure(url, "/affordances", "grasp", {"roles": ["tool"], "description": (
            "Close the gripper on the object from one approach direction and lift it "
            "(paper 004's graspability): the trials behind the approach densities.")})
        actor = _ensure(url, "/actors", "pr2", {"kind": "robot", "embodiment": "pr2-right-arm"})
        by_name = {o["name"]: o for o in chosen}
        specs = [spec_of(o["name"], o["properties"], o.get("attributes") or {}) for o in chosen]
        progress.print(f"grasping {len(specs)} objects {trials} times each")
        done = explore(specs, trials, seed=seed)   # in order: trials of each object in turn
        stored = 0
        for n, t in enumerate(done):
            external = f"grasp-{environment}-s{seed}-{by_name[t.tool]['id']}-{n % trials}"
            stored += _store_once(url, external, {
                "affordance_id": grasp["id"], "actor_id": actor["id"],
                "tool_id": by_name[t.tool]["id"], "source": "experiment", "success": t.success,
                # A trial whose drawn approach the arm could not reach fell back to the
                # geometric grasp: it is not a trial of an approach, so it says none
                # (as bench/grasp_density.py fits only steered trials).
                "effects": {
                    "executor": "sim", "approach": list(t.used) if t.steered else None,
                    "requested": list(t.requested) if t.requested else None,
                    "steered": t.steered, "failure": t.failure, "max_tilt_deg": MAX_TILT}})
        summary = {"environment": environment, "objects": len(specs), "trials": len(done),
                   "steered": sum(t.steered for t in done),
                   "carried": sum(t.success for t in done), "stored": stored}
        _emit(as_json, summary, lambda d: (
            _table("grasp trials", [d], list(d)),
            console.print("next: GET /objects/{id}/grasp-density, or execute a plan with "
                          "grasps: learned")))
