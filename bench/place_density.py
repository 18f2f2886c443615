"""GET /surfaces/{id}/place-density with and without the kept scene, side by side in one
run (figures for the closing note).

An answer needs the environment's simulated scene: the PR2 and every object built in
PyBullet and settled. ``app.services.surfaces.SCENES`` keeps the last few scenes by what
they are built of. Each round asks the same questions twice: once with the scenes
cleared first (every answer builds its scene, as before the cache), once with them kept
(the dashboard asking about one object after another, on the table and the tray). The
answers are compared, so the cache is only measured where it changes nothing.

Run: ``.venv/bin/python bench/place_density.py [--quick] [--rounds N]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one round of three questions")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)

    from sqlalchemy.orm import sessionmaker

    from app.config import PROJECT_ROOT
    from app.migrate import upgrade
    from app.services.bundled_data import load_bundled_data
    from app.services.surfaces import SCENES, place_density
    from graph.db import make_engine
    from sim.quiet import quiet

    folder = tempfile.mkdtemp(prefix="akg-bench-")
    engine = make_engine(f"sqlite:///{folder}/bench.db")
    upgrade(engine)
    sessions = sessionmaker(bind=engine)
    with sessions() as session:
        load_bundled_data(session=session, data_dir=PROJECT_ROOT / "data")
    objects = ["Apple", "Banana", "Coffee Cup", "Butter", "Cereal Bowl", "Honey"]
    questions = [(f"breakfast.{surface}", name) for name in objects
                 for surface in ("tray", "table")]
    rounds = 1 if args.quick else args.rounds
    if args.quick:
        questions = questions[:3]

    def ask(surface: str, name: str) -> tuple[float, dict]:
        with sessions() as session:
            start = time.perf_counter()
            answer = place_density(session=session, surface_id=surface, object_ref=name,
                                   resolution=0.01)
            return time.perf_counter() - start, answer

    cold, warm, built = [], [], 0
    with quiet():
        ask(*questions[0])    # imports and the first PyBullet world, in neither column
        for _ in range(rounds):
            answers = {}
            for question in questions:
                SCENES.clear()
                seconds, answers[question] = ask(*question)
                cold.append(seconds)
            SCENES.clear()
            before = SCENES.built
            for question in questions:
                seconds, answer = ask(*question)
                assert answer == answers[question], question
                warm.append(seconds)
            built += SCENES.built - before
    cold_ms, warm_ms = statistics.median(cold) * 1000, statistics.median(warm) * 1000
    print(f"{len(questions)} questions x {rounds} rounds on breakfast (table and tray, "
          f"{len(objects)} objects); answers identical")
    print(f"  built every time: median {cold_ms:7.1f} ms")
    print(f"  scene kept:       median {warm_ms:7.1f} ms "
          f"({built} scenes built for {len(warm)} answers)")
    print(f"  ratio: {cold_ms / warm_ms:.1f}x")


if __name__ == "__main__":
    main()
