"""Predictions of pairs: the ranking and explanations against a brute-force reference, and the
bounds on the work one request may ask for."""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.schemas.predictions import MAX_RANKED_PAIRS, MAX_TOP_PAIRS
from app.services.predictions import top_pairs
from graph import beliefs
from graph.beliefs import current_universe, load_all
from learning.explanations import explain_pair
from tests import rules
from tests.factories import assert_problem


@pytest.fixture(autouse=True)
def _fresh_beliefs():
    """The per-process belief cache is keyed by (row id, version) only, and a rolled-back
    test's SQLite row ids are reused by the next test for other affordances: start empty."""
    beliefs._CACHE.clear()


def _stable_order(votes: np.ndarray, k: int) -> list[int]:
    """The reference: a stable sort of every pair, heaviest first, the diagonal left out."""
    n = len(votes)
    order = np.argsort(-votes, axis=None, kind="stable")
    return [int(f) for f in order if f // n != f % n][:k]


@settings(max_examples=200, deadline=None)
@given(n=st.integers(1, 12), k=st.integers(1, 200), levels=st.integers(1, 5),
       seed=st.integers(0, 2**32 - 1))
def test_top_pairs_equals_a_stable_sort_of_every_pair(n, k, levels, seed):
    # Few distinct vote levels, so most pairs tie and the tie-break is what is tested.
    votes = np.random.default_rng(seed).integers(0, levels, (n, n)) / levels
    assert top_pairs(votes, k).tolist() == _stable_order(votes, k)


def _random_objects(client, count: int, seed: int = 0) -> list[dict]:
    schema = client.get("/property-categories").json()
    rng = random.Random(seed)
    values = [(c["name"], [v["name"] if isinstance(v, dict) else v for v in c["values"]])
              for c in schema]
    objects = [{"name": f"o{i}", "properties": {name: rng.choice(choices)
                                                for name, choices in values}}
               for i in range(count)]
    # Some objects share every value, so their pairs tie exactly.
    for i in range(0, count - 1, 5):
        objects[i + 1]["properties"] = dict(objects[i]["properties"])
    return objects


def _learn_a_little(client) -> None:
    """Pools from the demonstrations, then a few outcomes so that weights are not uniform."""
    client.post("/hypotheses/generate", json={"affordances": ["stack", "insert"]})
    toy = {o["id"]: o for o in client.get("/objects", params={"environment": "toy",
                                                              "limit": 100}).json()["items"]}
    for _ in range(2):
        for e in client.post("/experiments/select", json={"environment": "toy", "k": 2}).json():
            client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
            tool = toy[e["tool_id"]]["properties"]
            affected = toy[e["affected_id"]]["properties"]
            client.post(f"/experiments/{e['id']}/outcome", json={
                "actor": "pr2", "success": rules.outcome(e["affordance"], tool, affected)})


def test_ranked_pairs_and_explanations_equal_the_brute_force(client, session):
    """Every listed pair, its certainty, label and explanation are what ranking all pairs
    with a stable sort and explaining each with ``explain_pair`` give (the service ranks
    by partition and explains once per distinct code)."""
    _learn_a_little(client)
    objects = _random_objects(client, 20)
    pairs, labels = 20 * 19, set()
    for threshold in (0.33, 0.01):
        body = client.post("/predictions", json={"objects": objects, "top_pairs": 300,
                                                 "threshold": threshold}).json()
        universe = current_universe(session)
        codes = universe.encode_many([o["properties"] for o in objects])
        beliefs = load_all(session, ["stack", "insert"], universe=universe)
        listed = {a["affordance"]: a["pairs"] for a in body["affordances"]}
        for name, loaded in beliefs.items():
            belief = loaded.belief
            votes = belief.vote_pairs(codes, codes)
            expected = []
            for flat in _stable_order(votes, min(300, pairs)):
                t, a = divmod(flat, len(codes))
                why = explain_pair(belief, codes[t], codes[a], threshold=threshold)
                expected.append({"tool": objects[t]["name"], "affected": objects[a]["name"],
                                 "certainty": float(votes[t, a]), "affords": why.affords,
                                 "explanation": why.text})
            assert listed[name] == expected
            assert len({p["certainty"] for p in expected}) < len(expected)  # ties were ranked
            labels |= {p["affords"] for p in expected}
    assert labels == {True, False}  # both kinds of explanation were compared


def test_pairs_beyond_the_limits_are_422(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry", "stack"]})
    assert_problem(client.post("/predictions", json={"environment": "toy",
                                                     "top_pairs": MAX_TOP_PAIRS + 1}),
                   422, "top_pairs")
    assert client.post("/predictions", json={"environment": "toy",
                                             "top_pairs": MAX_TOP_PAIRS}).status_code == 200
    # Every ordered pair of the objects is voted on to rank them.
    many = int((1 + (1 + 4 * MAX_RANKED_PAIRS) ** 0.5) / 2) + 1
    assert many * (many - 1) > MAX_RANKED_PAIRS >= (many - 1) * (many - 2)
    objects = _random_objects(client, many)
    body = assert_problem(client.post("/predictions", json={"objects": objects}), 422,
                          "objects")
    assert str(MAX_RANKED_PAIRS) in body["detail"]
    assert_problem(client.post("/predictions", json={"objects": objects,
                                                     "affordances": ["stack"]}), 422, "objects")
    # Single-role affordances rank no pairs: as many objects as the body may hold.
    response = client.post("/predictions", json={"objects": objects, "affordances": ["carry"]})
    assert response.status_code == 200, response.text
    assert len(response.json()["affordances"][0]["objects"]) == many


@pytest.mark.parametrize("count, k", [(2, 1000), (3, 1)])
def test_few_objects_list_every_pair_or_k(client, count, k):
    client.post("/hypotheses/generate", json={"affordances": ["stack"]})
    body = client.post("/predictions", json={"objects": _random_objects(client, 5)[:count],
                                             "top_pairs": k}).json()
    [stack] = body["affordances"]
    assert len(stack["pairs"]) == min(k, count * (count - 1))
    assert all(p["tool"] != p["affected"] for p in stack["pairs"])


def test_concurrent_identical_questions_are_computed_once(app, client, monkeypatch):
    """After a change every reader's next request misses the cache at once; they share
    one computation (the service is instrumented, not replaced: it still computes)."""
    import anyio
    import httpx2

    from app.services import predictions as service

    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    calls = []
    real = service.compute_answer

    def counted(**kwargs):
        calls.append(1)
        return real(**kwargs)

    monkeypatch.setattr(service, "compute_answer", counted)
    body = {"environment": "toy", "threshold": 0.4}

    async def ask_many():
        transport = httpx2.ASGITransport(app=app)
        async with httpx2.AsyncClient(transport=transport, base_url="http://test") as http:
            results = []

            async def ask():
                results.append(await http.post("/predictions", json=body))

            async with anyio.create_task_group() as group:
                for _ in range(12):
                    group.start_soon(ask)
            return results

    answers = anyio.run(ask_many)
    assert {r.status_code for r in answers} == {200}
    assert len({r.content for r in answers}) == 1
    assert len(calls) == 1
