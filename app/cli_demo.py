"""``akg demo``: the paper's whole story against a running service, through its public
API only, in seven steps a person reads in seconds.

1. the bundled data (schema, affordances, actors, environments, ground truth) is loaded
   where missing; 2. the training environment's demonstrations are ingested from their
   recorded streams (segmented by the service's perception pipeline); 3. hypotheses are
   generated; 4. a learning run chooses experiments by information gain and tries them
   on the simulated PR2 (or the ground-truth table), with a progress bar; 5. the target
   environment is predicted, with explanations, and scored against its ground truth;
   6. the tray task is planned (PDDL written to ``--out``); 7. the plan is executed on
   the simulated PR2. It ends by saying where to look.

Every step reads the service's state first, so the demo is idempotent and resumable:
data and streams already there are kept (by name, by the streams' external ids), and a
step whose work is done is shown again, not redone, unless a step before it redid its
own (new demonstrations are generated from, the run learns from new pools, a new run's
knowledge gets a new plan, a new plan is executed). A run still going is followed and an
interrupted one resumed; so is an execution. Interrupting the demo (Ctrl-C) leaves
the service's run or execution going; ``akg demo`` again picks it up.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn

from app.cli_http import DEFAULT_URL, URL, _key_headers, _table, console
from graph.names import name_key

__all__ = ["register", "Api", "DemoError"]

EXECUTORS = ("sim", "sim-scene", "table")
ACTIVE = ("queued", "running")
POLL_SECONDS = 0.5
#: Page and batch sizes, below the service's default limits (AKG_MAX_PAGE_SIZE and
#: AKG_MAX_BATCH_ITEMS are 1000) and any a lab would sensibly set.
PAGE = BATCH = 100
#: How a run ends when it has learned what its environment can teach.
FINISHED = ("stopping rule",)


def say(text: str) -> None:
    """A line of the demo's story, left for the terminal to wrap (tests read it whole)."""
    console.print(text, soft_wrap=True)


def _plain(text: Any) -> str:
    """Text from the service, shown as it is (never read as rich markup)."""
    return escape(str(text))


class DemoError(Exception):
    """A request the demo cannot go on without was refused; the message says which."""


class Api:
    """The service's public API with the caller's key; waits out 429s (Retry-After) and
    retries reads after a transport error."""

    def __init__(self, url: str):
        import httpx2 as httpx  # here, not at the top: `akg --help` starts without it

        self.transport_error = httpx.TransportError
        self.url = url.rstrip("/")
        self.http = httpx.Client(base_url=self.url, headers=_key_headers(), timeout=120)

    def call(self, method: str, path: str, *, allow: tuple[int, ...] = (),
             **kwargs: Any) -> tuple[int, Any]:
        for attempt in range(6):
            try:
                response = self.http.request(method, path, **kwargs)
            except self.transport_error as error:
                if method == "GET" and attempt < 5:
                    time.sleep(0.5 * (attempt + 1))
                    continue
                raise DemoError(f"cannot reach {self.url}: {error}; is the service "
                                f"running (make run)?") from error
            if response.status_code == 429 and attempt < 5:
                time.sleep(float(response.headers.get("retry-after", "1")))
                continue
            break
        try:
            body = response.json() if response.content else None
        except ValueError:   # not JSON: a proxy's error page, say
            body = None
        if response.status_code >= 400 and response.status_code not in allow:
            detail = body.get("detail", "") if isinstance(body, dict) else response.text[:200]
            where = f" ({body['field']})" if isinstance(body, dict) and body.get("field") else ""
            raise DemoError(f"{method} {path}: {response.status_code} {detail}{where}")
        return response.status_code, body

    def get(self, path: str, **params: Any) -> Any:
        return self.call("GET", path, params=params)[1]

    def post(self, path: str, body: Any = None, **kwargs: Any) -> Any:
        return self.call("POST", path, json=body, **kwargs)[1]

    def total(self, path: str, **params: Any) -> int:
        """How many items a listing has."""
        return self.get(path, **params, limit=1)["total"]

    def items(self, path: str, **params: Any) -> list[dict]:
        """Every item of a listing (a page of ``items``, or a plain list)."""
        out, offset = [], 0
        while True:
            page = self.get(path, **params, limit=PAGE, offset=offset)
            if isinstance(page, list):
                return page
            out += page["items"]
            offset += len(page["items"])
            if not page["items"] or offset >= page["total"]:
                return out


@dataclass
class Summary:
    """What the demo did, for its closing lines (the README's test reads them)."""

    pools: list[dict] = field(default_factory=list)
    #: Whether a step redid its work; each later step redoes its own only then (a step
    #: already done is shown again), so a rerun makes nothing twice.
    changed: bool = False
    #: The run whose outcome the rest of the story uses.
    run: dict | None = None
    predictions: str = ""
    accuracy: str = ""
    plan: str = ""
    execution: str = ""
    look: list[tuple[str, str]] = field(default_factory=list)


def _read(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _add(rows: dict, what: str, created: int, kept: int) -> None:
    row = rows.setdefault(what, {"what": what, "created": 0, "kept": 0})
    row["created"] += created
    row["kept"] += kept


def _count(rows: dict, what: str, created: bool) -> None:
    _add(rows, what, int(created), int(not created))


def load(api: Api, data: Path) -> None:
    """Step 1: what ``data/`` holds and the service does not, created through the API."""
    rows: dict[str, dict] = {}
    have = {name_key(c["name"]) for c in api.get("/property-categories")}
    for position, c in enumerate(_read(data / "property_schema.json")["categories"]):
        new = name_key(c["name"]) not in have
        if new:
            api.post("/property-categories", {**c, "position": position})
        _count(rows, "property categories", new)
    for path, kind in (("/affordances", "affordances"), ("/actors", "actors")):
        have = {name_key(a["name"]) for a in api.items(path)}
        for item in _read(data / f"{kind}.json")[kind]:
            new = name_key(item["name"]) not in have
            if new:
                api.post(path, item)
            _count(rows, kind, new)
    environments = []
    for path in sorted((data / "environments").glob("*.json")):
        env = _read(path)
        found = api.get("/environments", name=env["name"])["items"]
        _count(rows, "environments", not found)
        env_id = (found[0] if found else api.post("/environments", {
            "name": env["name"], "description": env.get("description", "")}))["id"]
        have = {name_key(o["name"]) for o in api.items("/objects", environment_id=env_id)}
        missing = [{**o, "environment_id": env_id} for o in env["objects"]
                   if name_key(o["name"]) not in have]
        for start in range(0, len(missing), BATCH):
            api.post("/objects/bulk", {"items": missing[start:start + BATCH]})
        _add(rows, "objects", len(missing), len(env["objects"]) - len(missing))
        _add(rows, "ground-truth labels",
             *_missing_labels(api, data / "ground_truth" / path.name, env["name"]))
        environments.append({"environment": env["name"], "objects": len(env["objects"])})
    _table("1/7  the bundled data", list(rows.values()), ["what", "created", "kept"])
    say("    environments: " + ", ".join(
        f"{e['environment']} ({e['objects']} objects)" for e in environments))


def _missing_labels(api: Api, path: Path, environment: str) -> tuple[int, int]:
    """Put the file's ground-truth labels the service lacks (never replacing one); the
    numbers put and kept."""
    if not path.is_file():
        return 0, 0
    doc = _read(path)

    def key(label):
        return (label["affordance"], name_key(label["tool"]),
                name_key(label["affected"]) if label.get("affected") else None)

    have = {key(label) for label in api.get("/ground-truth", environment=environment)}
    missing = [{k: label[k] for k in ("affordance", "tool", "affected", "label", "rate")}
               for label in doc["labels"] if key(label) not in have]
    if missing:
        api.call("PUT", "/ground-truth", json={"environment": environment, "labels": missing,
                                                "source": doc.get("source", "bundled")})
    return len(missing), len(doc["labels"]) - len(missing)


def ingest_streams(api: Api, data: Path, environment: str, summary: Summary) -> None:
    """Step 2: each recorded stream of the environment's demonstrations, segmented by the
    service; recorded under the demonstration's id unless an action has that id."""
    rows: dict[str, dict] = {}
    for path in sorted((data / "demonstrations").glob("*.json")):
        doc = _read(path)
        if name_key(doc["environment"]) != name_key(environment):
            continue
        for demo in doc["demonstrations"]:
            stream = data / "streams" / doc["environment"] / f"{demo['id']}.jsonl"
            if not stream.is_file():
                continue
            there = any(api.total("/actions", external_id=i)
                        for i in (demo["id"], f"{demo['id']}#1"))
            params = {"environment": doc["environment"], "actor": doc["actor"],
                      "external_id": demo["id"]}
            if there:
                params["dry_run"] = "true"
            status, answer = api.call(
                "POST", "/demonstrations/stream", params=params, allow=(409,),
                content=stream.read_bytes(), headers={"Content-Type": "application/x-ndjson"})
            if status == 409:    # recorded meanwhile (another demo, a retry)
                there, answer = True, api.call(
                    "POST", "/demonstrations/stream", params={**params, "dry_run": "true"},
                    content=stream.read_bytes(),
                    headers={"Content-Type": "application/x-ndjson"})[1]
            perceived = [s for s in answer["segments"] if s["action"]]
            agrees = any((s["action"], name_key(s["tool"]),
                          name_key(s["affected"]) if s["affected"] else None)
                         == (demo["affordance"], name_key(demo["tool"]),
                             name_key(demo["affected"]) if demo.get("affected") else None)
                         for s in perceived)
            row = rows.setdefault(demo["affordance"], {
                "affordance": demo["affordance"], "streams": 0, "samples": 0,
                "perceived as shown": 0, "recorded now": 0, "already in the graph": 0})
            row["streams"] += 1
            row["samples"] += answer["samples"]
            row["perceived as shown"] += agrees
            recorded = bool(answer["recorded"])
            summary.changed |= recorded
            row["recorded now"] += recorded
            row["already in the graph"] += there
    _table(f"2/7  demonstrations of {environment} from their recorded streams",
           list(rows.values()), ["affordance", "streams", "samples", "perceived as shown",
                                 "recorded now", "already in the graph"])


def _before(pool: dict) -> float:
    """The pool's uncertainty from the demonstrations alone: its consistent models, equally
    likely before any experiment."""
    return math.log2(max(pool["consistent"], 1))


def generate(api: Api, summary: Summary) -> None:
    """Step 3: pools from the demonstrations (every recorded outcome replayed), unless
    there are pools and no demonstration came in step 2."""
    if summary.changed or not api.get("/pools"):
        data = api.post("/hypotheses/generate", {})
        pools = data["pools"] if isinstance(data, dict) else data
        summary.changed, how = True, "generated from the demonstrations"
    else:
        pools, how = api.get("/pools"), "generated before; no new demonstration since"
    _table(f"3/7  hypotheses {how}", [
        {"pool": f"{p['affordance']}/{p['role']}", "candidate models": p["salient_super_set"],
         "consistent with them": p["consistent"], "uncertainty": f"{_before(p):.2f} bits"}
        for p in pools], ["pool", "candidate models", "consistent with them", "uncertainty"])


def _finished(run: dict) -> bool:
    """The run ended because its environment had nothing left worth trying."""
    reason = str((run.get("result") or {}).get("reason", ""))
    return run["status"] == "done" and reason.startswith(FINISHED)


def learn(api: Api, environment: str, executor: str, max_experiments: int, seed: int,
          summary: Summary) -> None:
    """Step 4: follow the run still going, resume an interrupted one, or start one."""
    runs = [r for r in api.items("/runs") if name_key(r["environment"]) == name_key(environment)
            and r["executor"] == executor]
    going = [r for r in runs if r["status"] in ACTIVE]
    if going:
        run, how = going[0], "following the run already going"
    elif runs and runs[0]["status"] == "interrupted":
        run, how = api.post(f"/runs/{runs[0]['id']}/resume"), "resuming the interrupted run"
    elif runs and _finished(runs[0]) and not summary.changed:
        run, how = runs[0], "done, with the same demonstrations: shown again"
    else:
        run = api.post("/runs", {"environment": environment, "executor": executor,
                                 "max_experiments": max_experiments, "seed": seed})
        how = "a new run"
    summary.changed |= not how.endswith("shown again")
    where = "the simulated PR2" if executor.startswith("sim") else "the ground-truth table"
    say(f"\n4/7  experiments chosen by information gain, tried on {where}: "
                  f"run {run['id']} ({how})")
    with Progress(TextColumn("    run {task.fields[run]}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total} experiments"),
                  TextColumn("{task.fields[uncertainty]}"), console=console) as bar:
        task = bar.add_task("run", total=run["max_experiments"], run=run["id"],
                            uncertainty="")
        while True:
            run = api.get(f"/runs/{run['id']}")
            bits = sum(p["entropy_bits"] for p in api.get("/pools"))
            bar.update(task, completed=run["experiments_done"],
                       uncertainty=f"pools' uncertainty {bits:.1f} bits")
            if run["status"] not in ACTIVE:
                break
            time.sleep(POLL_SECONDS)
    if run["status"] != "done":
        raise DemoError(f"run {run['id']} ended {run['status']}: {run.get('error') or ''}")
    pools = api.get("/pools")
    summary.pools, summary.run = pools, run
    done = api.total("/experiments", status="done", environment=environment)
    say(f"    run {run['id']}: {run['experiments_done']} experiments "
                  f"({run['result']['reason']}); {done} experiments in {environment} in all")
    _table("    the pools shrink: each outcome reweighs the models (Bayes' rule)", [
        {"pool": f"{p['affordance']}/{p['role']}", "models": p["consistent"],
         "effective now": f"{2 ** p['entropy_bits']:.2f}",
         "bits: before -> now": f"{_before(p):.2f} -> {p['entropy_bits']:.2f}",
         "outcomes": p["evidence"]} for p in pools],
        ["pool", "models", "effective now", "bits: before -> now", "outcomes"])


def _mark(certainty: float | None, affords: bool | None) -> str:
    if certainty is None:
        return ""
    return f"{'yes' if affords else 'no '} {certainty:4.0%}"


def predict(api: Api, environment: str, train: str, summary: Summary) -> None:
    """Step 5: every object of the target environment, with the explanation of carry;
    the best pairs of the two-role affordances; accuracy against the ground truth."""
    data = api.post("/predictions", {"environment": environment, "top_pairs": 3})
    affordances = [a["affordance"] for a in data["affordances"]]
    rows: dict[str, dict] = {}
    why: dict[str, list[str]] = {}
    for a in data["affordances"]:
        for o in a["objects"]:
            row = rows.setdefault(o["name"], {"object": o["name"]})
            row[a["affordance"]] = _mark(o["certainty"], o["affords"])
            if a["affordance"] == "carry":
                verdict, _, reason = o["explanation"].partition(": ")
                why.setdefault(f"{verdict.split(' (')[0]}: {reason or verdict}",
                               []).append(o["name"])
    _table(f"5/7  predictions for {environment}, learned in {train}", list(rows.values()),
           ["object", *affordances])
    _table("    why, for carry", [{"explanation": k, "objects": ", ".join(v)}
                                  for k, v in why.items()], ["explanation", "objects"])
    pairs = [{"affordance": a["affordance"], "tool": p["tool"], "affected": p["affected"],
              "certainty": f"{p['certainty']:.0%}"}
             for a in data["affordances"] for p in a["pairs"]]
    if pairs:
        _table("    best pairs", pairs, ["affordance", "tool", "affected", "certainty"])
    summary.predictions = (f"{len(rows)} objects of {environment} x {len(affordances)} "
                           f"affordances predicted")
    status, scored = api.call("POST", "/evaluations", json={"environment": environment},
                              allow=(404, 422))
    if status < 400 and scored["results"]:
        _table("    against the measured ground truth", [
            {"affordance": r["affordance"], "cases": r["cases"],
             "accuracy": f"{r['accuracy']:.0%}",
             "false yes / false no": f"{r['false_positive']} / {r['false_negative']}"}
            for r in scored["results"]], ["affordance", "cases", "accuracy",
                                          "false yes / false no"])
        summary.accuracy = ", ".join(f"{r['affordance']} {r['accuracy']:.0%}"
                                     for r in scored["results"])


def _when(text: str) -> datetime:
    """An API timestamp (ISO 8601, ``Z`` or an offset) as an aware datetime."""
    when = datetime.fromisoformat(text.replace("Z", "+00:00"))
    return when if when.tzinfo else when.replace(tzinfo=timezone.utc)


def _short(reason: str) -> str:
    """A left-out reason without its details: 'no room on the tray', 'cannot carry:
    certainty 0.00 is below the trust 0.33' (GET /plans/{id} has them all)."""
    head, _, _ = reason.partition(": ")
    return head if head.startswith("no room") else reason.split(" (")[0]


def plan(api: Api, environment: str, out: Path, summary: Summary) -> dict:
    """Step 6: the newest tray plan, made after the run, when nothing before was redone;
    else a new one. Its PDDL is written to ``out``."""
    learned_at = _when(summary.run["updated_at"]) if summary.run else None
    plans = [p for p in api.items("/plans", environment=environment)
             if p["goal"] == "tray" and p["parent_id"] is None]
    if (plans and not summary.changed and learned_at is not None
            and _when(plans[0]["created_at"]) > learned_at):
        made, how = plans[0], "made after the run, shown again"
    else:
        made = api.post("/plans", {"environment": environment, "goal": "tray"})
        how, summary.changed = "made now", True
    pddl = api.get(f"/plans/{made['id']}/pddl")
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for part in ("domain", "problem"):
        path = out / f"plan-{made['id']}-{part}.pddl"
        path.write_text(pddl[part], encoding="utf-8")
        files.append(str(path))
    say(f"\n6/7  plan {made['id']} for the tray task ({how}): {made['status']} "
                  f"with {made['planner']} in {made['seconds']:.2f} s, "
                  f"{'validated' if made['validated'] else 'NOT validated'}")
    steps = [{"#": s["index"] + 1, "action": s["action"], "object": s["tool"],
              "onto / into": s["affected"] or (f"tray slot {s['slot'] + 1}"
                                               if s["slot"] is not None else ""),
              "relies on": ", ".join(f"{r['affordance']} {r['certainty']:.0%}"
                                     for r in s["relies_on"])} for s in made["steps"]]
    _table("    steps", steps, ["#", "action", "object", "onto / into", "relies on"])
    if made["left_out"]:
        _table("    left out", [{"object": o["object"], "reason": _short(o["reason"])}
                                for o in made["left_out"]], ["object", "reason"])
    summary.plan = (f"plan {made['id']} {made['status']}, {len(made['steps'])} steps, "
                    f"{'validated' if made['validated'] else 'not validated'}")
    summary.look.append(("the PDDL files", " and ".join(files)))
    return made


def execute(api: Api, made: dict, executor: str, summary: Summary) -> None:
    """Step 7: the plan on the simulated PR2 (followed, or shown again when done)."""
    if not executor.startswith("sim"):
        say("\n7/7  execution: skipped (the table executor has no simulator; "
                      "`akg demo` with the sim executor runs the plan on the PR2)")
        summary.execution = "skipped (table executor)"
        return
    if made["status"] != "solved":
        say(f"\n7/7  execution: none (plan {made['id']} is {made['status']})")
        summary.execution = f"none (the plan is {made['status']})"
        return
    state = api.get(f"/plans/{made['id']}")
    how = "shown again"
    if state["execution_status"] in ACTIVE:
        how = "following the execution already going"
    elif summary.changed or state["execution_status"] in (None, "interrupted"):
        state = api.post(f"/plans/{made['id']}/execute", {})
        how = "started now"
    say(f"\n7/7  executing plan {made['id']} on the simulated PR2 ({how})")
    # The trace has one entry per manoeuvre (the place, stack or insert a pick and a carry
    # lead to).
    total = sum(1 for s in made["steps"] if s["action"] in ("place", "stack", "insert"))
    with Progress(TextColumn("    plan {task.fields[plan]}"), BarColumn(),
                  TextColumn("{task.completed} steps done, {task.fields[replans]} replans"),
                  console=console) as bar:
        task = bar.add_task("plan", total=total, plan=made["id"], replans=0)
        while True:
            state = api.get(f"/plans/{made['id']}")
            trace = state["trace"] or {}
            done = len(trace.get("steps", []))
            bar.update(task, completed=done, total=max(total, done),
                       replans=len(trace.get("replans", [])))
            if state["execution_status"] not in ACTIVE:
                break
            time.sleep(POLL_SECONDS * 2)
    trace = state["trace"] or {}
    _table("    steps", [{"#": s["n"], "action": s["action"], "object": s["tool"],
                          "onto / into": s["affected"] or "tray",
                          "outcome": "ok" if s["success"] else s["failure"]}
                         for s in trace.get("steps", [])],
           ["#", "action", "object", "onto / into", "outcome"])
    on_tray = trace.get("on_tray", [])
    say(f"    execution {state['execution_status']}: "
                  f"{len(trace.get('replans', []))} replans; on the tray: "
                  f"{', '.join(on_tray) or 'nothing'}")
    summary.execution = f"{state['execution_status']}, {len(on_tray)} objects on the tray"


def where_to_look(api: Api, summary: Summary) -> None:
    """The closing lines: what was shown, and where to look further."""
    look = [("the dashboard", f"{api.url}/dashboard/"),
            ("the API", f"{api.url}/docs")]
    snapped = next((e for e in api.get("/experiments", status="done", limit=50)["items"]
                    if api.get(f"/experiments/{e['id']}/snapshots")["snapshots"]), None)
    if snapped:
        look.append(("an experiment's snapshots",
                     f"{api.url}/experiments/{snapped['id']}/snapshots/after "
                     f"(and /before; the dashboard's #experiments)"))
    look += summary.look
    reports = api.get("/reports")
    if reports:
        look.append(("the evaluation report", f"{api.url}/reports/{reports[0]['name']}/"
                                              f"report.md (`akg evaluate` writes a new one)"))
    before = sum(_before(p) for p in summary.pools)
    after = sum(p["entropy_bits"] for p in summary.pools)
    reduced = sum(1 for p in summary.pools if p["entropy_bits"] < _before(p) - 1e-9)
    say("\n[bold]Summary[/bold]")
    for what, text in (
            ("pools reduced", f"{reduced} of {len(summary.pools)}: {before:.1f} -> "
                              f"{after:.1f} bits of uncertainty"),
            ("predictions", summary.predictions
             + (f" (accuracy {summary.accuracy})" if summary.accuracy else "")),
            ("plan", summary.plan), ("execution", summary.execution)):
        say(f"  {what:<14} {text}")
    say("\n[bold]Where to look[/bold]")
    for what, where in look:
        say(f"  {what:<26} {where}")


def run_demo(api: Api, *, data: Path, train: str, target: str, executor: str,
             max_experiments: int, seed: int, out: Path) -> Summary:
    summary = Summary()
    load(api, data)
    ingest_streams(api, data, train, summary)
    generate(api, summary)
    learn(api, train, executor, max_experiments, seed, summary)
    predict(api, target, train, summary)
    made = plan(api, target, out, summary)
    execute(api, made, executor, summary)
    where_to_look(api, summary)
    return summary


def register(cli: typer.Typer) -> None:
    @cli.command()
    def demo(
        executor: Annotated[str, typer.Option(
            help="sim: experiments and the plan on the simulated PR2; table: experiments "
                 "answered from the ground truth, no simulator (fast).")] = "sim",
        train: Annotated[str, typer.Option(help="Where the robot learns.")] = "toy",
        target: Annotated[str, typer.Option(help="Where it transfers and plans.")] = "breakfast",
        max_experiments: Annotated[int, typer.Option(min=1)] = 60,
        seed: Annotated[int, typer.Option(min=0)] = 0,
        out: Annotated[Path, typer.Option(help="Where the PDDL files go.")] = Path("var/demo"),
        url: URL = DEFAULT_URL,
    ) -> None:
        """The whole story against the running service: load, demonstrate from streams,
        generate, experiment by information gain, predict, plan and execute. Rerunnable;
        interrupted, it resumes."""
        from app.config import get_settings

        if executor not in EXECUTORS:
            say(f"[red]error:[/red] --executor must be one of {', '.join(EXECUTORS)}")
            raise typer.Exit(2)
        try:
            run_demo(Api(url), data=get_settings().data_dir, train=train, target=target,
                     executor=executor, max_experiments=max_experiments, seed=seed, out=out)
        except DemoError as error:
            say(f"[red]error:[/red] {_plain(error)}")
            raise typer.Exit(1) from None
        except KeyboardInterrupt:
            say("\ninterrupted: what the service runs goes on; `akg demo` again "
                          "picks it up where it is")
            raise typer.Exit(130) from None
