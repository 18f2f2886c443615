"""``akg generate-rooms``: rooms drawn from physical priors (:mod:`sim.rooms`), calibrated
on the simulated PR2, written as a data folder ``akg evaluate --rooms`` judges on."""

from __future__ import annotations

import json
import secrets
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated

import typer

__all__ = ["register", "write_calibration", "calibrate_rooms", "fresh_seeds", "with_rooms",
           "GENERATED"]

#: The committed generated rooms (their seeds are in each file's description and name).
GENERATED = Path(__file__).resolve().parents[1] / "data" / "generated"


def write_calibration(root: Path, truth: dict, failures: dict) -> Path:
    """Write ``ground_truth/<env>.json`` and ``failures/<env>.json`` under ``root``."""
    environment = truth["environment"]
    for folder, document in (("ground_truth", truth), ("failures", failures)):
        (root / folder).mkdir(parents=True, exist_ok=True)
        (root / folder / f"{environment}.json").write_text(json.dumps(document, indent=1) + "\n")
    return root / "ground_truth" / f"{environment}.json"


def fresh_seeds(count: int) -> list[int]:
    """``count`` seeds nobody chose (the committed rooms use small ones)."""
    return [1_000 + secrets.randbelow(10**9) for _ in range(count)]


def calibrate_rooms(seeds: Sequence[int], out: Path, *, objects: int = 14,
                    pairs: int | None = 60, trials: int = 3, noise: float = 0.01,
                    workers: int = 1, progress: Callable[[str], None] = lambda _: None
                    ) -> list[str]:
    """Draw a room per seed (:func:`sim.rooms.generate_room`), calibrate it and write
    ``environments/``, ``ground_truth/`` and ``failures/`` under ``out``; returns the
    rooms' names."""
    from sim.bodies import bodies_of
    from sim.calibration import calibrate, documents
    from sim.rooms import generate_room

    names = []
    for seed in seeds:
        room = generate_room(seed, objects)
        (out / "environments").mkdir(parents=True, exist_ok=True)
        (out / "environments" / f"{room['name']}.json").write_text(
            json.dumps(room, indent=1) + "\n")
        started = time.perf_counter()
        measured = calibrate(bodies_of(room["objects"]), trials=trials, noise=noise,
                             seed=seed, workers=workers, pairs=pairs)
        seconds = time.perf_counter() - started
        truth, failures = documents(room["name"], measured, trials=trials, noise=noise,
                                    seed=seed, pairs=pairs)
        path = write_calibration(out, truth, failures)
        progress(f"{path}: {len(measured)} cases in {seconds:.0f} s "
                 f"({len(measured) / seconds:.2f} cases/s, "
                 f"{len(measured) * trials / seconds:.2f} trials/s), "
                 f"{sum(m['label'] for m in measured)} afford")
        names.append(room["name"])
    return names


def with_rooms(data: Path, rooms: Path, scratch: Path) -> tuple[Path, tuple[str, ...]]:
    """A copy of the data folder ``data`` with the generated rooms of ``rooms`` added
    (their environments, ground truth and failures), at ``scratch``; and the rooms' names."""
    shutil.copytree(data, scratch, ignore=shutil.ignore_patterns("streams", "generated"))
    names = []
    for path in sorted((rooms / "ground_truth").glob("*.json")):
        names.append(path.stem)
        for folder in ("environments", "ground_truth", "failures"):
            source = rooms / folder / path.name
            if source.exists():
                (scratch / folder).mkdir(exist_ok=True)
                shutil.copyfile(source, scratch / folder / path.name)
    if not names:
        raise typer.BadParameter(f"{rooms} holds no calibrated room (ground_truth/*.json)",
                                 param_hint="--rooms")
    return scratch, tuple(names)


def register(cli: typer.Typer) -> None:
    @cli.command("generate-rooms")
    def generate_rooms(
        seeds: Annotated[list[int], typer.Argument(help="One room per seed.")],
        objects: Annotated[int, typer.Option(min=2, max=40, help="Objects per room.")] = 14,
        pairs: Annotated[int, typer.Option(
            min=0, help="Ordered pairs calibrated for stack and insert: a seeded sample "
                        "of this many; 0 for every pair.")] = 60,
        trials: Annotated[int, typer.Option(min=1, help="Seeded trials per case.")] = 3,
        noise: Annotated[float, typer.Option(min=0, max=0.05, help="Pose noise (m).")] = 0.01,
        workers: Annotated[int, typer.Option(min=1, help="Simulator processes.")] = 1,
        out: Annotated[Path, typer.Option(help="Data folder to write into.")] = GENERATED,
    ) -> None:
        """Draw a room per seed from physical priors (sim/rooms.py: values derived from the
        attributes), calibrate its labels on the simulated PR2 (every single-role case, a
        seeded sample of pairs) and write environments/, ground_truth/ and failures/ under
        --out."""
        calibrate_rooms(seeds, out, objects=objects, pairs=pairs or None, trials=trials,
                        noise=noise, workers=workers, progress=typer.echo)
