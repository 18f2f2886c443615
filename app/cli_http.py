"""``akg`` commands that drive a running service over HTTP (what a lab script or a robot
operator types): demonstrate, generate, select, claim, outcome, predict, run."""

from __future__ import annotations

import json
import os
import time
import uuid
from typing import Annotated, Any, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn
from rich.table import Table

from learning import DEFAULT_THRESHOLD

__all__ = ["register"]

URL = Annotated[str, typer.Option("--url", envvar="AKG_URL", help="Base URL of the service.")]
AS_JSON = Annotated[bool, typer.Option("--json", help="Print the JSON response.")]
DEFAULT_URL = os.environ.get("AKG_URL", "http://127.0.0.1:8000")
console = Console()


def _key_headers() -> dict[str, str]:
    """The API key: AKG_API_KEY, else the local admin key file (``akg keys local``)."""
    from app.config import get_settings

    key = os.environ.get("AKG_API_KEY")
    if not key:
        path = get_settings().local_key_file
        key = path.read_text().strip() if path.is_file() else None
    return {"Authorization": f"Bearer {key}"} if key else {}


def _call(url: str, method: str, path: str, *, retries: int = 0, **kwargs: Any) -> Any:
    """One request with the API key; ``retries`` more attempts after a transport error
    (only for requests that are safe to repeat: reads, or writes with an Idempotency-Key)."""
    import httpx2 as httpx  # here, not at the top: `akg --help` starts without it

    kwargs["headers"] = {**_key_headers(), **kwargs.get("headers", {})}
    for attempt in range(retries + 1):
        try:
            response = httpx.request(method, url.rstrip("/") + path, timeout=60, **kwargs)
            break
        except httpx.TransportError as error:
            if attempt < retries:
                time.sleep(0.5 * (attempt + 1))
                continue
            console.print(f"[red]error:[/red] cannot reach {url}: {error}")
            raise typer.Exit(2) from error
    if response.status_code >= 400:
        try:
            body = response.json()
            where = f" ({body['field']})" if body.get("field") else ""
            message = f"{body.get('title', 'error')}: {body.get('detail', '')}{where}"
        except ValueError:
            message = response.text
        console.print(f"[red]error {response.status_code}:[/red] {message}")
        raise typer.Exit(1)
    if response.status_code == 204 or not response.content:
        return None
    return response.json()


def _table(title: str, rows: list[dict[str, Any]], columns: list[str]) -> None:
    table = Table(title=title)
    for column in columns:
        table.add_column(column)
    for row in rows:
        table.add_row(*[_cell(row.get(c)) for c in columns])
    console.print(table)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}"
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return "" if value is None else str(value)


def _scalar(text: str) -> bool | float | str:
    """A command-line value as true/false, a number, or the text itself."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return float(text)
    except ValueError:
        return text


def _graph_cell(value: Any) -> str:
    """A Cypher value in a table cell: a node as (Label name), a relationship as [TYPE]."""
    if isinstance(value, dict) and "labels" in value and "properties" in value:
        props = value["properties"]
        return f"({value['labels'][0]} {props.get('name', props.get('id'))})"
    if isinstance(value, dict) and "type" in value and "start" in value:
        return f"{value['start']} -[{value['type']}]-> {value['end']}"
    return _cell(value)


def _emit(as_json: bool, data: Any, show) -> None:
    if as_json:
        typer.echo(json.dumps(data, indent=2))
    else:
        show(data)


_EXPERIMENT_COLUMNS = ["id", "affordance", "tool", "affected", "gain", "p_success", "status",
                       "claimed_by"]


def register(cli: typer.Typer) -> None:
    @cli.command()
    def demonstrate(
        affordance: Annotated[str, typer.Option()], tool: Annotated[str, typer.Option()],
        environment: Annotated[str, typer.Option()],
        affected: Annotated[Optional[str], typer.Option()] = None,
        actor: Annotated[str, typer.Option()] = "human-teleop",
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Record a demonstration (a successful action)."""
        body = {"affordance": affordance, "tool": tool, "affected": affected,
                "environment": environment, "actor": actor}
        data = _call(url, "POST", "/demonstrations", json=body)
        _emit(as_json, data, lambda d: _table("demonstrations", d,
                                              ["id", "affordance", "tool", "affected", "actor"]))

    @cli.command()
    def generate(
        affordance: Annotated[Optional[list[str]], typer.Option(help="Repeatable; all if none.")] = None,
        threshold: float = 0.2, epsilon: float = 0.05,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Generate hypothesis pools from the demonstrations (replaying every outcome)."""
        data = _call(url, "POST", "/hypotheses/generate",
                     json={"affordances": affordance or None, "threshold": threshold,
                           "epsilon": epsilon})
        _emit(as_json, data, lambda d: _table(
            "pools", d["pools"], ["affordance", "role", "power_set", "salient_super_set",
                                  "consistent", "size", "entropy_bits"]))

    @cli.command("select")
    def select_(
        environment: Annotated[str, typer.Option()], strategy: str = "info_gain",
        mode: str = "available",
        k: Annotated[int, typer.Option("--k", "-k", help="Experiments to propose.")] = 1,
        seed: int = 0,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Propose the experiments that would teach most."""
        data = _call(url, "POST", "/experiments/select",
                     json={"environment": environment, "strategy": strategy, "mode": mode,
                           "k": k, "seed": seed})
        _emit(as_json, data, lambda d: _table("proposed experiments", d, _EXPERIMENT_COLUMNS))

    @cli.command()
    def claim(
        experiment: Annotated[Optional[int], typer.Argument(help="Id; the best open one if left out.")] = None,
        actor: Annotated[str, typer.Option()] = "pr2", ttl: float = 60.0,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Claim an experiment under a lease."""
        if experiment is None:
            # One key for this claim: if the response is lost, the retry gets the same claim.
            key = {"Idempotency-Key": f"claim-{uuid.uuid4()}"}
            data = _call(url, "POST", "/experiments/next", json={"actor": actor,
                                                                "ttl_seconds": ttl},
                         headers=key, retries=2)
            if data is None:
                console.print("no open experiment")
                return
        else:
            data = _call(url, "POST", f"/experiments/{experiment}/claim",
                         json={"actor": actor, "ttl_seconds": ttl})
        _emit(as_json, data, lambda d: _table("claimed", [d], _EXPERIMENT_COLUMNS))

    @cli.command()
    def outcome(
        experiment: Annotated[int, typer.Argument()],
        success: Annotated[bool, typer.Option("--success/--failure")],
        actor: Annotated[str, typer.Option()] = "pr2",
        key: Annotated[Optional[str], typer.Option(help="Idempotency-Key (safe retries).")] = None,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Report the outcome of a claimed experiment."""
        headers = {"Idempotency-Key": key} if key else {}
        data = _call(url, "POST", f"/experiments/{experiment}/outcome",
                     json={"actor": actor, "success": success}, headers=headers)
        _emit(as_json, data, lambda d: _table(f"pools after experiment {experiment}", d["pools"],
                                              ["pool", "size", "entropy_bits"]))

    @cli.command()
    def predict(
        environment: Annotated[str, typer.Option()],
        affordance: Annotated[Optional[list[str]], typer.Option()] = None,
        threshold: float = DEFAULT_THRESHOLD, pairs: int = 5,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Predict what the environment's objects afford, with explanations."""
        data = _call(url, "POST", "/predictions",
                     json={"environment": environment, "affordances": affordance or None,
                           "threshold": threshold, "top_pairs": pairs})

        def show(d):
            for a in d["affordances"]:
                _table(a["affordance"], a["objects"], ["name", "certainty", "affords",
                                                       "explanation"])
                if a["pairs"]:
                    _table(f"{a['affordance']}: best pairs", a["pairs"],
                           ["tool", "affected", "certainty", "affords", "explanation"])
        _emit(as_json, data, show)

    @cli.command()
    def run(
        environment: Annotated[str, typer.Option()], max_experiments: int = 50,
        strategy: str = "info_gain", min_gain: float = 0.01, noise: float = 0.0, seed: int = 0,
        actor: str = "pr2", url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Start a learning run and follow its progress until it ends."""
        started = _call(url, "POST", "/runs", json={
            "environment": environment, "max_experiments": max_experiments,
            "strategy": strategy, "min_gain": min_gain, "noise": noise, "seed": seed,
            "actor": actor})
        run_id = started["id"]
        with Progress(TextColumn("run {task.fields[run]}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total} experiments"),
                      TextColumn("gain {task.fields[gain]}"), console=console,
                      disable=as_json) as bar:
            task = bar.add_task("run", total=max_experiments, run=run_id, gain="-")
            while True:
                state = _call(url, "GET", f"/runs/{run_id}")
                gain = state["last_gain"]
                bar.update(task, completed=state["experiments_done"],
                           gain="-" if gain is None else f"{gain:.3f}")
                if state["status"] not in ("queued", "running"):
                    break
                time.sleep(0.5)
        _emit(as_json, state, lambda d: (
            console.print(f"run {d['id']} {d['status']}: {d['experiments_done']} experiments"
                          f" ({(d['result'] or {}).get('reason', '')})"),
            _table("pools", (d["result"] or {}).get("pools", []), ["pool", "size", "entropy_bits"])))
        if state["status"] != "done":
            raise typer.Exit(1)

    @cli.command()
    def equivalences(
        variable: Annotated[Optional[str], typer.Option(help="The effect variable.")] = None,
        lower: Annotated[Optional[float], typer.Option(help="Effect above this.")] = None,
        upper: Annotated[Optional[float], typer.Option(help="Effect below this.")] = None,
        equals: Annotated[Optional[str], typer.Option(help="Effect equal to this.")] = None,
        affordance: Annotated[Optional[str], typer.Option(
            help="Instead of a variable: this affordance's success.")] = None,
        theta: float = 0.85,
        environment: Annotated[Optional[str], typer.Option()] = None,
        action: Annotated[Optional[list[str]], typer.Option(help="Repeatable.")] = None,
        actor: Annotated[Optional[list[str]], typer.Option(help="Repeatable.")] = None,
        unavailable_actor: Annotated[Optional[list[str]], typer.Option()] = None,
        unavailable_action: Annotated[Optional[list[str]], typer.Option()] = None,
        unavailable_object: Annotated[Optional[list[str]], typer.Option()] = None,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Which (actor, action, object) configurations reach an effect (paper 000)."""
        effect: dict[str, Any] = {"affordance": affordance} if affordance else {
            "variable": variable, "lower": lower, "upper": upper,
            "equals": _scalar(equals) if equals is not None else None}
        body = {"effect": {k: v for k, v in effect.items() if v is not None}, "theta": theta,
                "environment": environment, "actions": action or None,
                "actors": actor or None,
                "unavailable": {"actor": unavailable_actor or [],
                                "action": unavailable_action or [],
                                "object": unavailable_object or []}}
        data = _call(url, "POST", "/equivalences", json=body)

        def show(d):
            console.print(f"{d['records']} records; network (MDL score {d['score']:.1f}): "
                          + (", ".join(f"{a} -> {b}" for a, b in d["edges"]) or "no edges"))
            _table(f"P(effect) per configuration (theta {d['theta']})", d["configurations"],
                   ["actor", "action", "object", "probability", "trials", "above"])
            rows = []
            for p in d["pairs"]:
                a, b = d["configurations"][p["a"]], d["configurations"][p["b"]]
                actor_view = p["actor_perspective"]
                rows.append({
                    "a": f"{a['actor']} {a['action']} {a['object']}",
                    "b": f"{b['actor']} {b['action']} {b['object']}",
                    "actor perspective": f"{actor_view['row']}: {actor_view['conclusion']}"
                    + (" (inconsistent)" if actor_view["inconsistent"] else ""),
                    "object perspective": f"{p['object_perspective']['row']}: "
                                          f"{p['object_perspective']['conclusion']}"})
            _table("equivalent pairs", rows, ["a", "b", "actor perspective",
                                              "object perspective"])
        _emit(as_json, data, show)

    @cli.command()
    def cypher(
        query: Annotated[str, typer.Argument(help="A read-only Cypher query.")],
        param: Annotated[Optional[list[str]], typer.Option(
            "--param", "-p", help="name=value (the value is read as JSON when it parses, "
                                  "else as text); repeat for more.")] = None,
        limit: Annotated[Optional[int], typer.Option(min=1, help="At most this many rows.")] = None,
        timeout_ms: Annotated[Optional[int], typer.Option(min=1, help="Time limit.")] = None,
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Ask the knowledge graph in Cypher; print the rows as a table."""
        parameters: dict[str, Any] = {}
        for item in param or []:
            name, sep, value = item.partition("=")
            if not sep or not name:
                console.print(f"[red]error:[/red] --param {item!r} is not name=value")
                raise typer.Exit(2)
            try:
                parameters[name] = json.loads(value)
            except ValueError:
                parameters[name] = value
        body: dict[str, Any] = {"query": query, "parameters": parameters}
        if limit is not None:
            body["limit"] = limit
        if timeout_ms is not None:
            body["timeout_ms"] = timeout_ms
        data = _call(url, "POST", "/cypher", json=body, retries=2)

        def show(d):
            table = Table()
            for column in d["columns"]:
                table.add_column(column)
            for row in d["rows"]:
                table.add_row(*[_graph_cell(v) for v in row])
            console.print(table)
            more = " (truncated: raise --limit)" if d["truncated"] else ""
            console.print(f"{len(d['rows'])} rows{more} in {d['elapsed_ms']:.1f} ms, "
                          f"snapshot {d['as_of']['version']}")
        _emit(as_json, data, show)

    @cli.command()
    def plan(
        environment: Annotated[str, typer.Option()],
        goal: Annotated[str, typer.Option(help="tray: put what the robot can handle on the tray.")] = "tray",
        planner: Annotated[str, typer.Option(help="fast-downward or pyperplan.")] = "fast-downward",
        trust: Annotated[float, typer.Option(help="Certainty a prediction needs.")] = DEFAULT_THRESHOLD,
        slots: Annotated[Optional[int], typer.Option(help="Free slots of the tray (derived if absent).")] = None,
        strict: Annotated[bool, typer.Option("--strict", help="Every handled object or unsolvable.")] = False,
        max_tower: Annotated[int, typer.Option(min=0, help="Objects in one tower at most (0: no limit).")] = 2,
        room: Annotated[str, typer.Option(help="Without --slots: packed (each tower's own rectangle) or cells (equal cells).")] = "packed",
        timeout: float = 30.0, url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Plan a goal from the learned predictions; print the plan, what it leaves out and
        why, and where the PDDL is."""
        data = _call(url, "POST", "/plans", json={
            "environment": environment, "goal": goal, "planner": planner, "trust": trust,
            "slots": slots, "partial": not strict, "timeout_seconds": timeout,
            "max_tower": max_tower or None, "room": room})

        def show(d):
            console.print(f"plan {d['id']}: [bold]{d['status']}[/bold] with {d['planner']} in "
                          f"{d['seconds']:.2f} s ({len(d['steps'])} steps, {len(d['slots'])} slots"
                          f"{', validated' if d['validated'] else ''})")
            rows = []
            for s in d["steps"]:
                relied = s["relies_on"][0] if s["relies_on"] else {}
                target = s["affected"] or (f"slot {s['slot'] + 1}" if s["slot"] is not None else "")
                rows.append({"#": s["index"] + 1, "action": s["action"], "object": s["tool"],
                             "onto / into": target, "relies on": relied.get("affordance"),
                             "certainty": relied.get("certainty")})
            if rows:
                _table("steps", rows, ["#", "action", "object", "onto / into", "relies on",
                                       "certainty"])
            if d["left_out"]:
                _table("left out", d["left_out"], ["object", "reason"])
            for reason in d["reasons"]:
                console.print(f"- {reason}")
            console.print(f"PDDL: {url.rstrip('/')}{d['pddl']} (?part=domain or ?part=problem)")
        _emit(as_json, data, show)
        if data["status"] != "solved":
            raise typer.Exit(1)

    @cli.command()
    def execute(
        plan_id: Annotated[int, typer.Argument(help="The plan to execute.")],
        max_replans: int = 3, seed: int = 0, actor: str = "pr2",
        url: URL = DEFAULT_URL, as_json: AS_JSON = False,
    ) -> None:
        """Execute a plan on the simulated PR2, follow it with a progress bar and print the
        trace: steps and outcomes, replans, what ended on the tray."""
        started = _call(url, "POST", f"/plans/{plan_id}/execute",
                        json={"max_replans": max_replans, "seed": seed, "actor": actor})
        total = sum(1 for s in started["steps"] if s["action"] in ("place", "stack", "insert"))
        with Progress(TextColumn("plan {task.fields[plan]}"), BarColumn(),
                      TextColumn("{task.completed} steps done, {task.fields[replans]} replans"),
                      console=console, disable=as_json) as bar:
            task = bar.add_task("plan", total=total, plan=plan_id, replans=0)
            while True:
                state = _call(url, "GET", f"/plans/{plan_id}", retries=2)
                trace = state["trace"] or {}
                bar.update(task, completed=len(trace.get("steps", [])),
                           total=max(total, len(trace.get("steps", []))),
                           replans=len(trace.get("replans", [])))
                if state["execution_status"] not in ("queued", "running"):
                    break
                time.sleep(1.0)

        def show(d):
            t = d["trace"] or {}
            console.print(f"plan {d['id']}: execution [bold]{d['execution_status']}[/bold] "
                          f"({t.get('ended', '')})")
            _table("steps", [{"#": s["n"], "plan": s["plan"], "action": s["action"],
                              "object": s["tool"], "onto / into": s["affected"] or "tray",
                              "outcome": "ok" if s["success"] else s["failure"],
                              "s": s["wall_seconds"]} for s in t.get("steps", [])],
                   ["#", "plan", "action", "object", "onto / into", "outcome", "s"])
            for r in t.get("replans", []):
                console.print(f"- after step {r['after']}: replanned as plan {r['plan']} "
                              f"({r['status']}), filtering {r['filtered']}")
            console.print(f"on the tray: {', '.join(t.get('on_tray', [])) or 'nothing'}")
        _emit(as_json, state, show)
        if state["execution_status"] != "done":
            raise typer.Exit(1)
