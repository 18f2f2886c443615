"""The evaluation harness on a tiny hand-made world finishes in seconds, and its figures
equal values computed by hand; the report and its figures are written.

The world: two ordinal categories, weight (light, heavy) and size (small, large); carry
succeeds exactly for light objects. Two demonstrations carry light small objects, so the
pool holds four models: ⊤, light, small, light ∧ small. The training environment has one
object of each combination, the target three.
"""

from __future__ import annotations

import json

import pytest

from app.study import StudyConfig, run_study
from app.study_report import generalisation, summary, write_report

OBJECTS = {"ls": ("light", "small"), "ll": ("light", "large"), "hs": ("heavy", "small"),
           "hl": ("heavy", "large")}


def _environment(name, keys):
    return {"name": name, "description": "", "objects": [
        {"name": k, "properties": {"weight": OBJECTS[k][0], "size": OBJECTS[k][1]},
         "attributes": {"dimensions_m": [0.05] * 3 if OBJECTS[k][1] == "small" else [0.3] * 3,
                        "mass_kg": 0.1 if OBJECTS[k][0] == "light" else 2.5}}
        for k in keys]}


def _truth(name, keys):
    return {"environment": name, "source": "by hand", "labels": [
        {"affordance": "carry", "tool": k, "affected": None, "label": OBJECTS[k][0] == "light"}
        for k in keys]}


@pytest.fixture
def world(tmp_path):
    root = tmp_path / "data"
    for folder in ("environments", "demonstrations", "ground_truth"):
        (root / folder).mkdir(parents=True)
    files = {
        "property_schema.json": {"categories": [
            {"name": "weight", "ordinal": True, "values": ["light", "heavy"]},
            {"name": "size", "ordinal": True, "values": ["small", "large"]}]},
        "affordances.json": {"affordances": [{"name": "carry", "roles": ["tool"]}]},
        "actors.json": {"actors": [{"name": "human-teleop", "kind": "human"},
                                   {"name": "pr2", "kind": "robot"}]},
        "environments/train.json": _environment("train", ["ls", "ll", "hs", "hl"]),
        "environments/target.json": _environment("target", ["ls", "hs", "ll"]),
        "demonstrations/train.json": {"environment": "train", "actor": "human-teleop",
                                      "demonstrations": [
                                          {"id": "d1", "affordance": "carry", "tool": "ls"},
                                          {"id": "d2", "affordance": "carry", "tool": "ls"}]},
        "ground_truth/train.json": _truth("train", ["ls", "ll", "hs", "hl"]),
        "ground_truth/target.json": _truth("target", ["ls", "hs", "ll"]),
    }
    for name, document in files.items():
        (root / name).write_text(json.dumps(document))
    return root


def test_the_study_of_a_tiny_world_equals_the_hand_computation(world, tmp_path):
    config = StudyConfig(name="tiny", data_dir=world, training="train",
                         targets=("target", "train"), strategies=("info_gain", "random"),
                         random_seeds=2, checkpoints=(1, 2), max_experiments=40,
                         noise_levels=(0.2,), transfer_k=(1, 2), sim_noise=None)
    report = run_study(config)
    pools = report["pools"]
    carry = pools["generated"]["carry/tool"]
    assert (carry["power_set"], carry["consistent"]) == (2 ** 4, 4)
    assert carry["effective"] == pytest.approx(4.0)
    # Four objects tell the four models apart: at least two experiments are needed.
    assert pools["lower_bounds"]["carry/tool"] == {"classes": 4, "lower_bound": 2}

    [gain] = [a for a in report["arms"] if a["strategy"] == "info_gain"]
    assert gain["experiments"] >= 2 and gain["stop_reason"].startswith("stopping rule")
    # Observation only: light-small is carried by every model (yes); heavy-small and
    # light-large by two of four (0.5 >= 0.33: yes): right, wrong, right.
    observed = gain["scores"]["observational"]["target"]["carry"]
    assert (observed["tp"], observed["fp"], observed["tn"], observed["fn"]) == (2, 1, 0, 0)
    assert observed["accuracy"] == pytest.approx(2 / 3)
    assert observed["balanced_accuracy"] == pytest.approx(0.5)
    # After the interventions the model "light" carries the weight: all right.
    learned = gain["scores"]["interventional"]["target"]["carry"]
    assert learned["accuracy"] == 1.0 and learned["balanced_accuracy"] == 1.0
    assert report["pools"]["final"]["info_gain-0"]["carry/tool"]["effective"] < 1.5
    # Baselines on the target (truth yes, no, yes): "no" 1/3, "yes" 2/3; the training
    # environment's labels are tied (2 of 4), so its majority says "no".
    base = report["baselines"]["target"]["carry"]
    assert base["all_no"]["accuracy"] == pytest.approx(1 / 3)
    assert base["all_yes"]["accuracy"] == pytest.approx(2 / 3)
    assert base["majority"]["accuracy"] == pytest.approx(1 / 3)
    assert {"after 1", "after 2"} <= set(gain["scores"])
    assert len([a for a in report["arms"] if a["strategy"] == "random"]) == 2

    heads = summary(report)
    assert heads["info_gain"]["observational accuracy"][0] == pytest.approx(2 / 3)
    assert heads["info_gain"]["interventional accuracy"][0] == 1.0
    assert heads["baselines"]["all_no accuracy"] == pytest.approx(1 / 3)

    folder = tmp_path / "reports" / "tiny"
    markdown = write_report(report, folder).read_text()
    for figure in ("fig7_pools", "fig8_accuracy"):
        assert (folder / f"{figure}.png").read_bytes().startswith(b"\x89PNG")
        assert b"<svg" in (folder / f"{figure}.svg").read_bytes()[:500]
        assert f"![{figure}]({figure}.png)" in markdown
    assert "| target | carry | 3 | 66.7 / 50.0 | 100.0 / 100.0 |" in markdown
    assert json.loads((folder / "report.json").read_text())["summary"]["info_gain"]
    # The expressibility ceiling: "light" says carry exactly in both environments, and the
    # pool (⊤, light, small, light ∧ small) holds it.
    ceiling = report["ceilings"]["target"]["carry"]
    assert (ceiling["cases"], ceiling["positives"]) == (3, 2)
    assert ceiling["majority_share"] == pytest.approx(2 / 3)
    assert ceiling["accuracy"] == 1.0 and ceiling["balanced_accuracy"] == 1.0
    assert ceiling["best"]["accuracy"]["logic"] == "weight=light ⇒ carry"
    assert ceiling["pool"]["models"] == 4 and ceiling["pool"]["accuracy"] == 1.0
    assert set(report["ceilings"]) == {"target", "train"}
    _assert_ceilings_bound(report)
    assert heads["info_gain"]["observational accuracy of ceiling"][0] == pytest.approx(2 / 3)
    assert heads["baselines"]["ceiling accuracy"] == 1.0
    assert "| target | carry | 3 | 66.7 / 50.0 | 100.0 / 100.0 | 100.0 / 100.0 | " \
           "100.0 / 100.0 |" in markdown
    assert "## Expressibility ceiling" in markdown
    assert "- target / carry: `weight=light ⇒ carry`" in markdown
    # Noise study: each flip rate with the noise-aware posterior and with hard pruning.
    assert [(r["flip"], r["epsilon"]) for r in report["noise_study"]] == [
        (f, e) for f in config.noise_levels for e in (0.05, 0.0)]
    assert all(set(r["survival"]) == {"carry/tool"} for r in report["noise_study"])
    assert "## Noise study" in markdown
    # Active transfer in the target: already right after toy learning, and it stays so.
    transfer = report["transfer"]["target"]
    assert transfer["scores"]["0"]["carry"]["accuracy"] == 1.0
    assert all(s["carry"]["accuracy"] == 1.0 for s in transfer["scores"].values())
    assert "## Active transfer" in markdown
    # The SVM baseline on the same evidence: weight decides carry, and it is right.
    assert report["svm"]["scores"]["target"]["carry"]["accuracy"] == 1.0
    assert "## The SVM baseline" in markdown
    assert "causal tool: `weight=light ⇒ carry" in markdown


def _assert_ceilings_bound(report):
    """Every ceiling is a share in [0, 1], at least the trivial baselines that a single
    model can express here, and at least every score of the causal learner on the same
    labels. (A vote over models can in principle exceed it; in this world the ceiling is
    reached, so nothing can.)"""
    for env, by_affordance in report["ceilings"].items():
        for affordance, c in by_affordance.items():
            assert 0 < c["accuracy"] <= 1 and 0 < c["balanced_accuracy"] <= 1
            assert 0.5 <= c["majority_share"] <= 1
            base = report["baselines"][env][affordance]
            for name in ("all_yes", "majority"):
                assert c["accuracy"] >= base[name]["accuracy"] - 1e-12
                assert c["balanced_accuracy"] >= base[name]["balanced_accuracy"] - 1e-12
            pool = c["pool"]
            assert pool["accuracy"] <= c["accuracy"] + 1e-12
            assert pool["balanced_accuracy"] <= c["balanced_accuracy"] + 1e-12
    scored = [phase for arm in report["arms"] for phase in arm["scores"].values()]
    scored += [row["scores"] for row in report["noise_study"]]
    scored += [{env: s} for env, t in report["transfer"].items() for s in t["scores"].values()]
    for scores in scored:
        for env, by_affordance in scores.items():
            for affordance, score in by_affordance.items():
                c = report["ceilings"][env][affordance]
                assert score["cases"] == c["cases"]
                assert score["accuracy"] <= c["accuracy"] + 1e-12
                assert score["balanced_accuracy"] <= c["balanced_accuracy"] + 1e-12


@pytest.mark.sim
def test_the_headline_run_on_the_simulated_pr2_is_compared_with_the_table(tmp_path):
    """The study's sim run on the bundled toy world (a few experiments): each outcome is a
    physical attempt, compared with the calibrated table."""
    config = StudyConfig(name="sim", strategies=("info_gain",), targets=("breakfast", "toy"),
                         max_experiments=4, sim_max_experiments=4, checkpoints=(),
                         noise_levels=(), transfer_k=())
    report = run_study(config)
    sim = report["sim"]
    assert sim["experiments"] == 4 and sim["compared"] == 4
    # The same run given ideal objects: 4 experiments do not reach the stopping rule, so
    # nothing is built and it is the same run.
    assert report["sim_ideal"]["experiments"] == 4 and report["sim_ideal"]["built"] == []
    assert 0 <= sim["agreement"] <= 1 and sim["wall_per_experiment"] > 0
    assert set(sim["scores"]) == {"breakfast", "toy"}
    assert set(report["ceilings"]) == {"breakfast", "toy"}
    markdown = write_report(report, tmp_path / "sim").read_text()
    assert "## The headline run on the simulated PR2" in markdown
    assert "### Ideal objects" in markdown


def test_a_study_with_the_papers_hard_pruning_runs_its_noise_study_once_per_flip(world):
    """With ε = 0 as the study's own, the noise study's two posteriors are one: each flip
    level is run once, each on a database of its own (this crashed with TooManyRuns)."""
    config = StudyConfig(name="hard", data_dir=world, training="train", targets=("target",),
                         strategies=("info_gain",), epsilon=0.0, checkpoints=(1,),
                         max_experiments=10, noise_levels=(0.2, 0.4), transfer_k=(1,),
                         sim_noise=None)
    report = run_study(config)
    assert [(r["flip"], r["epsilon"]) for r in report["noise_study"]] == [(0.2, 0.0), (0.4, 0.0)]


def test_generated_rooms_are_reported_apart_with_intervals_gap_and_calibration(world, tmp_path):
    """Rooms marked generated are kept out of the headline (the bundled targets') and
    reported per affordance: mean over rooms with its interval, the gap to the bundled
    mean, the calibration figures and the targets met; certainties are scored by Brier
    and expected calibration error as computed by hand."""
    for name, keys in (("room-a", ["ls", "hs", "ll"]), ("room-b", ["hs", "hl"])):
        (world / "environments" / f"{name}.json").write_text(json.dumps(_environment(name, keys)))
        (world / "ground_truth" / f"{name}.json").write_text(json.dumps(_truth(name, keys)))
    config = StudyConfig(name="rooms", data_dir=world, training="train",
                         targets=("target", "room-a", "room-b", "train"),
                         strategies=("info_gain",), checkpoints=(1,), max_experiments=40,
                         noise_levels=(), transfer_k=(1,), sim_noise=None,
                         generated=("room-a", "room-b"))
    report = run_study(config)
    [gain] = report["arms"]
    # Observation only: certainties 1, 0.5, 0.5 against yes, no, yes.
    observed = gain["scores"]["observational"]["target"]["carry"]
    assert observed["brier"] == pytest.approx(1 / 6)
    assert observed["ece"] == pytest.approx(0.0)
    assert [b[0] for b in observed["bins"]] == [0, 0, 0, 0, 0, 2, 0, 0, 0, 1]
    heads = summary(report)           # the headline: the bundled target alone
    assert heads["info_gain"]["observational accuracy"][0] == pytest.approx(2 / 3)
    figures = generalisation(report)
    assert figures["rooms"] == ["room-a", "room-b"]
    mean = figures["rows"]["mean"]
    # room-a is right after learning; room-b (heavy only: no, no) too
    assert mean["generated accuracy"][0] == 1.0
    assert mean["gap accuracy"] == pytest.approx(0.0)
    # observational: room-a 2/3 (as the target); room-b 1/2 (heavy-small said yes at 0.5,
    # heavy-large no at 0.25)
    assert mean["generated observational accuracy"][0] == pytest.approx((2 / 3 + 1 / 2) / 2)
    assert mean["generated observational accuracy"][1] > 0      # an interval over 2 rooms
    markdown = write_report(report, tmp_path / "rooms").read_text()
    assert "## Generated rooms (2, drawn from physical priors" in markdown
    assert "| generalisation gap (accuracy) | 0.0% | <= 3.0% | yes |" in markdown
    assert (tmp_path / "rooms" / "fig9_reliability.png").read_bytes().startswith(b"\x89PNG")
