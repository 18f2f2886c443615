"""Rooms drawn from physical priors (sim/rooms.py): reproducible from their seed, values
derived from the attributes (never chosen), within the priors' ranges, buildable by the
simulator, accepted by the service as they are; and calibration's seeded pair sample."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from sim.calibration import PAIRED, SINGLE, cases_of
from sim.embodiment import EMBODIED, derivations
from sim.rooms import SHAPES, generate_room

SEEDS = range(1, 21)


def test_a_seed_gives_one_room_and_another_seed_another():
    assert generate_room(7) == generate_room(7)
    assert generate_room(7)["objects"] != generate_room(8)["objects"]
    assert len(generate_room(7, objects=5)["objects"]) == 5


@pytest.mark.parametrize("seed", SEEDS)
def test_the_embodiment_relative_values_are_those_the_attributes_derive(seed):
    room = generate_room(seed)
    names = [o["name"] for o in room["objects"]]
    assert len(set(names)) == len(names) == 14
    for o in room["objects"]:
        derived = derivations(o["properties"], o["attributes"], EMBODIED)
        assert set(derived) == set(EMBODIED), o["name"]
        assert all(d.decided for d in derived.values())
        assert {c: o["properties"][c] for c in EMBODIED} == {c: d.value
                                                              for c, d in derived.items()}
        x, y, z = o["attributes"]["dimensions_m"]
        assert all(0.003 <= v <= 0.45 for v in (x, y, z)), o
        assert 0.005 <= o["attributes"]["mass_kg"] <= 5.0, o
        assert o["properties"]["shape"] in SHAPES
        # the simulator builds no hole through a ring: a torus is drawn solid
        if o["properties"]["shape"] not in ("cuboid", "cube", "cylinder", "sphere", "disc"):
            assert o["properties"]["concavity"] == "none", o


def test_the_priors_vary_what_decides_outcomes():
    """Over 20 rooms every value of the embodiment-relative categories and of concavity
    occurs, and none is nearly all: the rooms are not one kind of object."""
    counts = Counter()
    for seed in SEEDS:
        for o in generate_room(seed)["objects"]:
            for category in (*EMBODIED, "concavity"):
                counts[(category, o["properties"][category])] += 1
    total = 14 * len(SEEDS)
    for category, values in {"size": 3, "weight": 3, "height": 2, "base": 2, "top": 2,
                             "concavity": 4}.items():
        seen = {v: n for (c, v), n in counts.items() if c == category}
        assert len(seen) == values, (category, seen)
        assert max(seen.values()) < 0.95 * total, (category, seen)


def test_the_service_loads_generated_rooms_and_their_sampled_labels_as_they_are(session,
                                                                              tmp_path):
    from app.cli_rooms import GENERATED, with_rooms
    from app.config import PROJECT_ROOT
    from app.services.bundled_data import load_bundled_data

    data = tmp_path / "data"
    (data / "environments").mkdir(parents=True)
    for name in ("property_schema.json", "affordances.json", "actors.json"):
        (data / name).write_text((PROJECT_ROOT / "data" / name).read_text())
    for seed in (101, 102):
        room = generate_room(seed)
        (data / "environments" / f"{room['name']}.json").write_text(json.dumps(room))
    merged, names = with_rooms(data, GENERATED, tmp_path / "merged")
    assert len(names) >= 10
    report = load_bundled_data(session=session, data_dir=merged)
    assert report["objects"]["created"] == 14 * (2 + len(names))
    labels = sum(len(json.loads(p.read_text())["labels"])
                 for p in (GENERATED / "ground_truth").glob("*.json"))
    assert report["ground truth"]["created"] == labels


def test_calibration_samples_pairs_by_seed_and_tries_each_for_stack_and_insert():
    names = [f"o{i}" for i in range(14)]
    every = cases_of(names)
    assert len(every) == len(SINGLE) * 14 + len(PAIRED) * 14 * 13
    sampled = cases_of(names, pairs=60, seed=3)
    assert sampled == cases_of(names, pairs=60, seed=3)
    assert sampled != cases_of(names, pairs=60, seed=4)
    singles = [c for c in sampled if c[2] is None]
    assert singles == [c for c in every if c[2] is None]
    by_affordance = {a: [(t, o) for x, t, o in sampled if x == a] for a in PAIRED}
    assert all(len(p) == 60 == len(set(p)) for p in by_affordance.values())
    assert by_affordance["stack"] == by_affordance["insert"]
    assert set(sampled) <= set(every)
    assert cases_of(names, pairs=500) == every


def _committed():
    from app.cli_rooms import GENERATED

    return sorted((GENERATED / "ground_truth").glob("*.json"))


def test_at_least_ten_generated_rooms_are_committed_as_their_seeds_draw_them():
    from app.cli_rooms import GENERATED

    files = _committed()
    assert len(files) >= 10
    for path in files:
        truth = json.loads(path.read_text())
        room = json.loads((GENERATED / "environments" / path.name).read_text())
        assert room == generate_room(truth["seed"], len(room["objects"])), path.stem
        names = [o["name"] for o in room["objects"]]
        measured = [(x["affordance"], x["tool"], x["affected"]) for x in truth["labels"]]
        assert measured == cases_of(names, truth.get("sampled_pairs"), truth["seed"])
        assert all(x["label"] == (x["rate"] >= 0.5) for x in truth["labels"])
        assert (GENERATED / "failures" / path.name).exists()


@pytest.mark.sim
@pytest.mark.slow
@pytest.mark.parametrize("index", [0, 5])
def test_a_case_of_a_generated_room_is_reproduced_by_the_simulator(index):
    from app.cli_rooms import GENERATED
    from sim.bodies import bodies_of
    from sim.calibration import run_case

    path = _committed()[index]
    truth = json.loads(path.read_text())
    room = json.loads((GENERATED / "environments" / path.name).read_text())
    label = next((x for x in truth["labels"] if 0 < x["rate"] < 1),
                 next(x for x in truth["labels"] if x["affected"] and x["label"]))
    again = run_case(bodies_of(room["objects"]), (label["affordance"], label["tool"],
                                                  label["affected"]),
                     truth["trials"], truth["pose_noise_m"], truth["seed"])
    again.pop("failures")
    assert again == label


def test_an_object_with_requested_values_is_drawn_from_the_priors_or_refused():
    """sim.rooms.object_with (issue 37, part 3): the object's attributes derive exactly the
    requested values (one each, or any of a set); values no material of the priors has
    together are refused, not built as something else."""
    from sim.rooms import object_with

    wanted = {"shape": ("cylinder", "cuboid"), "concavity": "high", "size": "medium",
              "weight": "light", "height": "raised"}
    found = object_with(wanted, seed=3)
    assert found is not None
    properties, attributes = found["properties"], found["attributes"]
    assert properties["shape"] in wanted["shape"] and properties["concavity"] == "high"
    derived = {c: d.value for c, d in derivations(properties, attributes, EMBODIED).items()}
    assert derived["size"] == "medium" and derived["weight"] == "light"
    assert all(properties[c] == v for c, v in derived.items())
    assert object_with(wanted, seed=3) == found  # seeded
    # Soft materials of the priors are rough (fabric, foam, rubber, silicone) or organic.
    assert object_with({"rigidity": "soft", "surface": "smooth"}, tries=2_000) is None
    assert object_with({"shape": "sphere", "base": "steady", "concavity": "none"},
                       tries=2_000) is None
