"""Calibrated ground truth (``akg calibrate``): every case measured once, labels from
rates, and a sample of cases reproduced by the simulator with the recorded seeds."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from sim.bodies import bodies_of
from sim.calibration import cases_of, run_case
from sim.judge import REASONS

DATA = Path(__file__).resolve().parents[2] / "data"
FILES = sorted((DATA / "ground_truth").glob("*.json"))


def _load(path: Path):
    truth = json.loads(path.read_text())
    objects = json.loads((DATA / "environments" / f"{truth['environment']}.json").read_text())
    return truth, bodies_of(objects["objects"])


def test_every_bundled_environment_is_calibrated():
    assert [p.stem for p in FILES] == sorted(p.stem for p in (DATA / "environments").glob("*.json"))


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_every_case_is_measured_once_and_labelled_by_its_rate(path):
    truth, bodies = _load(path)
    measured = [(x["affordance"], x["tool"], x["affected"]) for x in truth["labels"]]
    assert sorted(measured, key=str) == sorted(cases_of(list(bodies)), key=str)
    assert all(x["label"] == (x["rate"] >= 0.5) for x in truth["labels"])


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
@pytest.mark.sim
@pytest.mark.slow
def test_a_sample_of_cases_is_reproduced_by_the_simulator(path):
    truth, bodies = _load(path)
    # One case that affords, one that does not and one with mixed trials, where they exist.
    rng = random.Random(0)
    groups = ([x for x in truth["labels"] if x["rate"] == 1.0],
              [x for x in truth["labels"] if x["rate"] == 0.0],
              [x for x in truth["labels"] if 0.0 < x["rate"] < 1.0])
    sample = [rng.choice(group) for group in groups if group]
    assert len(sample) >= 2
    for label in sample:
        case = (label["affordance"], label["tool"], label["affected"])
        again = run_case(bodies, case, truth["trials"], truth["pose_noise_m"], truth["seed"])
        failures = again.pop("failures")
        assert again == label, case
        assert len(failures) == round(truth["trials"] * (1 - label["rate"]))
        assert set(failures) <= set(REASONS), failures


def test_data_readme_lists_the_failure_reasons_of_every_environment():
    from sim.calibration import reason_table

    documents = [json.loads(p.read_text()) for p in sorted((DATA / "failures").glob("*.json"))]
    assert sorted(d["environment"] for d in documents) == [p.stem for p in FILES]
    readme = (DATA / "README.md").read_text()
    assert reason_table(documents) in readme, "regenerate the table: see data/README.md"
