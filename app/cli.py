"""The ``akg`` command line: ``serve``, ``migrate``, ``load-data``, and the HTTP client
commands of :mod:`app.cli_http`."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated, Optional

import typer

__all__ = ["cli", "main"]

cli = typer.Typer(help="akg: the causal affordance knowledge graph.", no_args_is_help=True,
                  add_completion=False)


#: Loggers that report every request at INFO: the HTTP commands' client.
_HTTP_LOGGERS = ("httpx2", "httpcore2")


def get_settings():
    """The settings (imported here, when a command runs: ``akg --help`` and the import of
    this module load neither pydantic-settings nor anything of the service)."""
    from app.config import get_settings as settings

    return settings()


@cli.callback()
def _options(
    verbose: Annotated[bool, typer.Option(
        "--verbose", help="Log every HTTP request the client commands make (as "
                          "AKG_LOG_LEVEL=debug does).")] = False,
) -> None:
    """akg: the causal affordance knowledge graph."""
    level = get_settings().log_level
    logging.basicConfig(level=level.upper(),
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.getLogger("alembic.runtime.plugins").setLevel(logging.WARNING)
    # The HTTP client logs each request at INFO; that line would follow every table.
    quiet = not verbose and level != "debug"
    for name in _HTTP_LOGGERS:
        logging.getLogger(name).setLevel(logging.WARNING if quiet else logging.NOTSET)


def _engine():
    from graph.db import make_engine

    return make_engine(get_settings().database_url)


@cli.command()
def serve(
    host: Annotated[Optional[str], typer.Option(help="Default: AKG_HOST or 127.0.0.1.")] = None,
    port: Annotated[Optional[int], typer.Option(help="Default: AKG_PORT or 8000.")] = None,
) -> None:
    """Serve the HTTP API (OpenAPI at /docs)."""
    import uvicorn

    settings = get_settings()
    # /ready inspects the migration state on every call; keep Alembic's notes out of the log.
    logging.getLogger("alembic.runtime.migration").setLevel(logging.WARNING)
    from app.logs import logging_config

    # akg's access line (app.middleware) carries the request id; uvicorn's would not.
    uvicorn.run("app.main:create_app", factory=True, host=host or settings.host,
                port=port or settings.port, log_level=settings.log_level,
                workers=settings.workers, access_log=False,
                # Forwarding headers only from the proxies the operator lists (none by
                # default; uvicorn alone would trust them from 127.0.0.1).
                proxy_headers=bool(settings.forwarded_allow_ips.strip()),
                forwarded_allow_ips=settings.forwarded_allow_ips.strip() or None,
                log_config=logging_config(level=settings.log_level, fmt=settings.log_format))


@cli.command("wait-for-db")
def wait_for_db(
    timeout: Annotated[float, typer.Option(help="Seconds to wait before giving up.")] = 60.0,
) -> None:
    """Wait until the database (AKG_DATABASE_URL) answers; exit 1 if it does not in time."""
    import time

    from sqlalchemy import text
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import SQLAlchemyError

    settings = get_settings()
    where = make_url(settings.database_url).render_as_string(hide_password=True)
    started = time.monotonic()
    engine = _engine()
    try:
        while True:
            try:
                with engine.connect() as connection:
                    connection.execute(text("SELECT 1"))
                break
            except SQLAlchemyError as error:
                if time.monotonic() - started > timeout:
                    typer.echo(f"error: the database at {where} did not answer within "
                               f"{timeout:g} s: {error.__cause__ or error}", err=True)
                    raise typer.Exit(code=1) from None
                time.sleep(0.5)
    finally:
        engine.dispose()
    typer.echo(f"the database at {where} answered after {time.monotonic() - started:.1f} s")


@cli.command()
def migrate(
    revision: Annotated[str, typer.Argument(help="Target revision.")] = "head",
) -> None:
    """Upgrade the database schema (AKG_DATABASE_URL) to REVISION."""
    from app import migrate as migrations

    from app.services.evidence import rebuild_stale
    from graph.db import make_sessionmaker

    engine = _engine()
    try:
        migrations.upgrade(engine, revision)
        with engine.connect() as connection:
            current, heads = migrations.migration_state(connection)
        rebuilt = []
        if current == heads:
            # Posteriors stored by an earlier release are rebuilt from the evidence.
            with make_sessionmaker(engine, immediate=True)() as session:
                rebuilt = rebuild_stale(session=session)
    finally:
        engine.dispose()
    typer.echo(f"database at revision {', '.join(sorted(current)) or 'base'}")
    if rebuilt:
        typer.echo(f"rebuilt the posteriors of {', '.join(rebuilt)} from the recorded evidence")


@cli.command("load-data")
def load_data(
    data_dir: Annotated[
        Optional[Path], typer.Option(help="Default: AKG_DATA_DIR or the bundled data/.")
    ] = None,
) -> None:
    """Load the bundled property schema, environments, objects and demonstrations (idempotent)."""
    from app.services.bundled_data import BundledDataError, load_bundled_data
    from graph.db import make_sessionmaker

    engine = _engine()
    try:
        with make_sessionmaker(engine)() as session:
            report = load_bundled_data(session=session,
                                       data_dir=data_dir or get_settings().data_dir)
    except BundledDataError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(code=1) from error
    finally:
        engine.dispose()
    width = max(len(name) for name in report)
    for name, counts in report.items():
        typer.echo(f"{name:<{width}}  created {counts['created']:>3}  "
                   f"updated {counts['updated']:>3}  kept {counts['kept']:>3}")


@cli.command()
def check(
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
    show: Annotated[int, typer.Option(help="Violations to list (all with --json).")] = 50,
) -> None:
    """Check the store's invariants (AKG_DATABASE_URL): outcomes, beliefs against a replay
    of their evidence, models, snapshots, events, storage. Exits 1 on any violation."""
    import json

    from app.services.consistency import check_store
    from graph.db import make_sessionmaker

    engine = _engine()
    try:
        with make_sessionmaker(engine)() as session:
            report = check_store(session)
            session.rollback()
    finally:
        engine.dispose()
    if as_json:
        typer.echo(json.dumps(report.as_dict(), indent=1))
    else:
        document = report.as_dict()
        typer.echo(f"{'check':<10} {'examined':>9} {'violations':>10}")
        for row in document["checks"]:
            typer.echo(f"{row['check']:<10} {row['examined']:>9,} {row['violations']:>10,}")
        for v in report.violations[:show]:
            typer.echo(f"  {v.check}: {v.subject}: {v.detail}")
        if len(report.violations) > show:
            typer.echo(f"  ... and {len(report.violations) - show} more (--json lists all)")
        typer.echo("ok: no violations" if report.ok
                   else f"{len(report.violations)} violations")
    if not report.ok:
        raise typer.Exit(code=1)


@cli.command("export")
def export_(
    format: Annotated[str, typer.Option(
        "--format", help="json (the store, restorable), graphml, neo4j-csv (a zip) or "
                         "cypher.")] = "json",
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="File to write (default: akg.json, akg.graphml, akg-neo4j.zip or "
                      "akg.cypher); - for standard output.")] = None,
    dialect: Annotated[str, typer.Option(help="cypher: neo4j or ladybug.")] = "neo4j",
) -> None:
    """Export the knowledge graph of the database (AKG_DATABASE_URL) to a file."""
    import sys
    from types import SimpleNamespace

    from app.services import interchange
    from graph.db import make_sessionmaker

    if format not in interchange.FORMATS:
        typer.echo(f"error: --format must be one of {', '.join(interchange.FORMATS)}", err=True)
        raise typer.Exit(code=2)
    if dialect not in ("neo4j", "ladybug"):
        typer.echo("error: --dialect must be neo4j or ladybug", err=True)
        raise typer.Exit(code=2)
    engine = _engine()
    state = SimpleNamespace(settings=get_settings(), sessionmaker=make_sessionmaker(engine))
    try:
        if out is not None and str(out) == "-":
            interchange.export_to(sys.stdout.buffer, state=state, kind=format, dialect=dialect)
            return
        target = out or Path(interchange.FILENAMES[format])
        with open(target, "wb") as handle:
            size = interchange.export_to(handle, state=state, kind=format, dialect=dialect)
    finally:
        reader = getattr(state, "cypher_reader", None)
        if reader is not None:
            reader.close()
        engine.dispose()
    typer.echo(f"wrote {target} ({size / 1e6:.2f} MB, {format})")


@cli.command("import")
def import_(
    source: Annotated[Path, typer.Argument(help="An akg JSON export (akg export).")],
) -> None:
    """Restore an akg JSON export into the database (AKG_DATABASE_URL), which must be
    migrated and empty (akg migrate, without akg load-data)."""
    from app.services.interchange import restore
    from graph.db import make_sessionmaker
    from graph.errors import GraphError

    engine = _engine()
    try:
        with make_sessionmaker(engine, immediate=True)() as session, \
                open(source, "rb") as handle:
            counts = restore(session=session, source=handle)
    except GraphError as error:
        typer.echo(f"error: {error.detail}", err=True)
        raise typer.Exit(code=1) from error
    finally:
        engine.dispose()
    rows = sum(counts.values())
    typer.echo(f"imported {rows} rows into {len(counts)} tables from {source}")


def _bundled_bodies(root: Path, environment: str):
    """Simulator bodies of a bundled environment's objects (loads the simulator)."""
    import json

    from sim.bodies import bodies_of

    path = root / "environments" / f"{environment}.json"
    return bodies_of(json.loads(path.read_text())["objects"])


@cli.command("record-demonstrations")
def record_demonstrations(
    environment: Annotated[str, typer.Option(help="A bundled environment.")] = "toy",
    data_dir: Annotated[
        Optional[Path], typer.Option(help="Default: AKG_DATA_DIR or the bundled data/.")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the scenes.")] = 0,
) -> None:
    """Perform the environment's bundled demonstrations on the simulated PR2 and write their
    streams to data/streams/ENVIRONMENT/ (ingest them with POST /demonstrations/stream)."""
    import json

    from sim.demonstrator import demonstrate

    root = data_dir or get_settings().data_dir
    demos = json.loads((root / "demonstrations" / f"{environment}.json").read_text())
    bodies = _bundled_bodies(root, environment)
    for r in demonstrate(bodies, demos["demonstrations"], root / "streams" / environment,
                         seed=seed):
        where = r.path.name if r.path else f"not recorded: {r.reason}"
        typer.echo(f"{r.id}  {r.affordance} {r.tool}{' -> ' + r.affected if r.affected else ''}"
                   f"  {where}")


@cli.command()
def calibrate(
    environment: Annotated[str, typer.Option(help="A bundled environment.")],
    trials: Annotated[int, typer.Option(min=1, help="Seeded trials per case.")] = 3,
    noise: Annotated[float, typer.Option(min=0, max=0.05, help="Pose noise (m).")] = 0.01,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    workers: Annotated[int, typer.Option(min=1, help="Simulator processes.")] = 1,
    data_dir: Annotated[
        Optional[Path], typer.Option(help="Default: AKG_DATA_DIR or the bundled data/.")
    ] = None,
) -> None:
    """Measure ground truth on the simulated PR2: every single-role affordance on every
    object and every ordered pair for stack and insert; writes data/ground_truth/NAME.json
    and the physical reasons of the failed trials to data/failures/NAME.json."""
    import time

    from app.cli_rooms import write_calibration
    from sim.calibration import calibrate as measure
    from sim.calibration import documents

    root = data_dir or get_settings().data_dir
    bodies = _bundled_bodies(root, environment)
    started = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if done % 20 == 0 or done == total:
            typer.echo(f"{done}/{total} cases, {time.perf_counter() - started:.0f} s", err=True)

    measured = measure(bodies, trials=trials, noise=noise, seed=seed, workers=workers,
                       progress=progress)
    truth, failures = documents(environment, measured, trials=trials, noise=noise, seed=seed)
    path = write_calibration(root, truth, failures)
    labels = truth["labels"]
    positive = sum(label["label"] for label in labels)
    typer.echo(f"{path}: {len(labels)} cases, {positive} afford, "
               f"{time.perf_counter() - started:.0f} s")


@cli.command()
def evaluate(
    name: Annotated[str, typer.Option(help="Report folder name under --out.")] = "default",
    out: Annotated[Path, typer.Option(help="Folder of reports.")] = Path("reports"),
    training: Annotated[str, typer.Option(help="Environment learned in.")] = "toy",
    seeds: Annotated[int, typer.Option(min=1, help="Seeds of the random strategy.")] = 5,
    noise: Annotated[float, typer.Option(min=0, max=0.5,
                                         help="Probability of flipping an outcome.")] = 0.0,
    epsilon: Annotated[float, typer.Option(min=0, max=0.49, help="Outcome noise ε.")] = 0.05,
    quick: Annotated[bool, typer.Option(help="info_gain and linear only, 50 experiments.")] = False,
    rooms: Annotated[Optional[Path], typer.Option(
        help="A folder of generated rooms (akg generate-rooms; the committed ones: "
             "data/generated) to judge on beside the bundled ones.")] = None,
    fresh: Annotated[int, typer.Option(
        min=0, help="Draw this many new rooms from fresh seeds (calibrated first, on "
                    "--workers processes) and judge on them instead of --rooms.")] = 0,
    workers: Annotated[int, typer.Option(min=1, help="Simulator processes for --fresh.")] = 2,
    data_dir: Annotated[
        Optional[Path], typer.Option(help="Default: AKG_DATA_DIR or the bundled data/.")
    ] = None,
) -> None:
    """Run the paper's study on fresh databases of its own (nothing of AKG_DATABASE_URL is
    touched) and write reports/NAME/report.md, report.json and the figures."""
    import tempfile
    import time

    from app.cli_rooms import calibrate_rooms, fresh_seeds, with_rooms
    from app.study import StudyConfig, run_study
    from app.study_report import write_report

    # The study migrates a dozen scratch databases: keep Alembic's notes off the terminal.
    logging.getLogger("alembic.runtime.migration").setLevel(logging.WARNING)
    root = data_dir or get_settings().data_dir
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="akg-rooms-") as scratch:
        if fresh:
            seeds_drawn = fresh_seeds(fresh)
            typer.echo(f"fresh rooms from seeds {' '.join(map(str, seeds_drawn))}", err=True)
            rooms = Path(scratch) / "fresh"
            calibrate_rooms(seeds_drawn, rooms, workers=workers,
                            progress=lambda line: typer.echo(line, err=True))
        generated: tuple[str, ...] = ()
        if rooms is not None:
            root, generated = with_rooms(root, rooms, Path(scratch) / "data")
        targets = tuple(sorted(p.stem for p in (root / "ground_truth").glob("*.json")))
        config = StudyConfig(name=name, data_dir=root, training=training,
                             targets=tuple(t for t in targets if t != training) + (training,),
                             random_seeds=seeds, noise=noise, epsilon=epsilon,
                             generated=generated,
                             **({"strategies": ("info_gain", "linear"), "max_experiments": 50}
                                if quick else {}))
        report = run_study(config, progress=lambda line: typer.echo(line, err=True))
    path = write_report(report, out / name)
    typer.echo(f"{path} ({time.perf_counter() - started:.0f} s)")


def _register_http_commands() -> None:
    from app.cli_demo import register as register_demo
    from app.cli_http import register
    from app.cli_keys import keys
    from app.cli_rooms import register as register_rooms
    from app.cli_trials import register as register_trials

    register(cli)
    register_trials(cli)
    register_rooms(cli)
    register_demo(cli)
    cli.add_typer(keys, name="keys")


_register_http_commands()


def main() -> None:
    cli()
