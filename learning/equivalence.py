"""Affordance equivalence (paper 000): a Bayesian network over interaction records, its
queries, and the equivalence operator.

Each interaction record is one attempt: who acted (``actor``), what it did (``action``),
the object's perceptual features, and the measured effects. These are the variables of a
discrete Bayesian network:

- **Discretisation** (continuous effects and features, for structure learning): a
  one-dimensional Gaussian mixture fitted to the variable's values, with the number of
  components (1 to :data:`MAX_COMPONENTS`, at most one per :data:`MIN_PER_STATE`
  records) chosen by BIC; each run of consecutive sorted
  values the mixture assigns to one component is one state. The rule is data-driven (the
  effects a robot measures cluster: moved or not, reached or short), and a variable
  whose values form one cluster has one state and drops out of the structure.
- **Structure** by hill climbing over single-edge additions, removals and reversals
  with the MDL score, which is BIC for multinomial tables (paper 000, eq. 6:
  LL − |B| log N / 2; pgmpy's ``HillClimbSearch`` with ``bic-d``), from the empty graph
  and then from ``restarts`` seeded random graphs, the best score kept: random restarts
  are this module's escape from local maxima, where the paper uses simulated annealing
  (a climb from the empty graph alone can stop at a wrongly oriented optimum; the tests
  show one).
- **Parameters** by maximum likelihood (counts; a parent configuration never seen gets a
  uniform table, and :attr:`Probability.trials` says how many records back an answer).
- **Queries** P(lower < effect < upper | evidence) by exact inference (variable
  elimination). The learned structure is kept and the queried variable is
  re-discretised at the query's own bounds (below, inside, above), its tables refitted by
  maximum likelihood: the answer is then the counted share inside the bounds, not an
  approximation from bins that straddle them.

The equivalence operator (:func:`equivalences`) lists every observed (actor, action,
object) configuration whose probability of the effect exceeds θ (default 0.85, the
paper's) and classifies each pair of them with :mod:`learning.equivalence_tables`.

pgmpy is imported lazily: it takes seconds to import, and only this module uses it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from math import inf, isfinite
from typing import Any

import numpy as np

from learning.equivalence_tables import Comparison, Configuration, Element, compare
from learning.errors import InvalidParameter, UnknownValue

__all__ = ["MAX_COMPONENTS", "MIN_PER_STATE", "THETA", "Record", "Bins", "Effect", "Network",
           "Probability", "Rated", "Equivalences", "discretise", "learn_network", "equivalences",
           "configurations"]

#: The most mixture components (states) a continuous variable is given.
MAX_COMPONENTS = 6
#: The fewest records per mixture component (state) of a continuous variable.
MIN_PER_STATE = 5
#: The paper's equivalence threshold.
THETA = 0.85
#: The variables every record has, beside its features and effects.
FIXED = ("actor", "action")


@dataclass(frozen=True)
class Record:
    """One interaction: actor, action, object, its features and the measured effects."""

    actor: str
    action: str
    object: str
    features: Mapping[str, Any] = field(default_factory=dict)
    effects: Mapping[str, Any] = field(default_factory=dict)
    embodiment: str = ""


@dataclass(frozen=True)
class Bins:
    """States of a continuous variable: ``edges`` split the line into ``len + 1`` runs."""

    edges: tuple[float, ...]

    def state(self, value: float) -> str:
        i = int(np.searchsorted(np.asarray(self.edges), value, side="right"))
        return self.label(i)

    def label(self, i: int) -> str:
        lo = f"{self.edges[i - 1]:.4g}" if i > 0 else "-inf"
        hi = f"{self.edges[i]:.4g}" if i < len(self.edges) else "inf"
        return f"[{lo}, {hi})"

    @property
    def states(self) -> tuple[str, ...]:
        return tuple(self.label(i) for i in range(len(self.edges) + 1))


def discretise(values: Sequence[float], *, seed: int = 0,
               max_components: int = MAX_COMPONENTS) -> Bins:
    """Bins for ``values`` from a 1-D Gaussian mixture whose size BIC chooses.

    >>> rng = np.random.default_rng(0)
    >>> b = discretise([*rng.normal(0.0, 0.01, 30), *rng.normal(0.3, 0.01, 30)])
    >>> len(b.edges), 0.05 < b.edges[0] < 0.25
    (1, True)
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise InvalidParameter("continuous values must be finite and not empty",
                               field="values")
    distinct = np.unique(x)
    # a component needs MIN_PER_STATE points: on fewer, a mixture fits single points
    # with vanishing variance and BIC rewards it
    k_max = min(max_components, distinct.size, x.size // MIN_PER_STATE)
    if k_max <= 1:
        return Bins(())
    from sklearn.mixture import GaussianMixture

    column = x.reshape(-1, 1)
    fits = [GaussianMixture(k, random_state=seed, reg_covar=1e-6 * max(np.var(x), 1e-12))
            .fit(column) for k in range(1, k_max + 1)]
    best = min(fits, key=lambda g: g.bic(column))
    labels = best.predict(distinct.reshape(-1, 1))
    edges = tuple(float((distinct[i] + distinct[i + 1]) / 2)
                  for i in range(distinct.size - 1) if labels[i] != labels[i + 1])
    return Bins(edges)


@dataclass(frozen=True)
class Effect:
    """What an equivalence is about: ``lower < variable < upper``, or ``variable == equals``."""

    variable: str
    lower: float | None = None
    upper: float | None = None
    equals: Any = None

    def check(self) -> None:
        if self.equals is None and self.lower is None and self.upper is None:
            raise InvalidParameter("an effect needs bounds or a value", field="effect")
        if self.equals is not None and (self.lower is not None or self.upper is not None):
            raise InvalidParameter("an effect has bounds or a value, not both",
                                   field="effect.equals")
        for name in ("lower", "upper"):
            v = getattr(self, name)
            if v is not None and not isfinite(v):
                raise InvalidParameter(f"{name} must be finite", field=f"effect.{name}")
        if self.lower is not None and self.upper is not None and self.lower >= self.upper:
            raise InvalidParameter("lower must be below upper", field="effect.lower")


@dataclass(frozen=True)
class Probability:
    """P(effect | evidence), and how many records match the evidence exactly.

    ``value`` is None where the evidence has probability 0 under the maximum-likelihood
    tables (a combination of values no record shows, e.g. an object of another
    environment): the conditional is then undefined, and it is never above a threshold.
    """

    value: float | None
    trials: int

    def above(self, theta: float) -> bool:
        return self.value is not None and self.value > theta


def _pgmpy():
    with warnings.catch_warnings():
        # pgmpy 1.1 warns about its own internal use of a deprecated module.
        warnings.simplefilter("ignore", FutureWarning)
        from pgmpy.base import DAG
        from pgmpy.causal_discovery import HillClimbSearch
        from pgmpy.inference import VariableElimination
        from pgmpy.models import DiscreteBayesianNetwork
        from pgmpy.structure_score import BIC
    return DAG, HillClimbSearch, VariableElimination, DiscreteBayesianNetwork, BIC


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _state(v: Any) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


@dataclass
class Network:
    """A learned network: structure, states, and the records it was learned from."""

    records: tuple[Record, ...]
    variables: dict[str, tuple[str, ...]]
    edges: tuple[tuple[str, str], ...]
    score: float
    bins: dict[str, Bins]
    #: Variables with a single state (constant in the data): not in the structure.
    constant: dict[str, str]
    #: Every record's state of each variable (the discretised data it was learned from).
    columns: dict[str, list[str]] = field(default_factory=dict, repr=False, compare=False)

    def _column(self, variable: str) -> list[str]:
        if variable not in self.columns:
            self.columns[variable] = [self.state(variable, _value(r, variable))
                                      for r in self.records]
        return self.columns[variable]

    def state(self, variable: str, value: Any) -> str:
        """The state ``value`` falls in; :class:`UnknownValue` for one never seen."""
        if variable in self.bins and _is_number(value):
            return self.bins[variable].state(float(value))
        s = _state(value)
        known = self.variables.get(variable) or (
            (self.constant[variable],) if variable in self.constant else None)
        if known is None:
            raise UnknownValue(f"unknown variable {variable!r}", field=f"evidence.{variable}")
        if s not in known:
            raise UnknownValue(f"{variable} never took the value {s!r} in the records",
                               field=f"evidence.{variable}")
        return s

    def _known(self, variable: str, value: Any) -> bool:
        try:
            self.state(variable, value)
        except UnknownValue:
            return False
        return True

    def check_variable(self, variable: str, *, field: str) -> None:
        if variable not in self.variables and variable not in self.constant:
            raise UnknownValue(f"unknown variable {variable!r}; the records have "
                               f"{', '.join(sorted([*self.variables, *self.constant]))}",
                               field=field)

    def query(self, effect: Effect, evidence: Mapping[str, Any], *,
              unseen: str = "error") -> Probability:
        """P(effect | evidence) by exact inference on the learned structure."""
        return self.inference(effect, unseen=unseen)(evidence)

    def inference(self, effect: Effect, *, unseen: str = "error"):
        """A function of evidence giving P(effect | evidence): the tables are fitted once.

        ``unseen``: what a value the records never show does: ``error``
        (:class:`UnknownValue`), or ``ignore``: that variable is left out of the evidence
        (marginalised), as for an object of another environment whose colour the
        records never saw."""
        if unseen not in ("error", "ignore"):
            raise InvalidParameter("unseen is error or ignore", field="unseen")
        effect.check()
        self.check_variable(effect.variable, field="effect.variable")
        inside = [self._inside(effect, _value(r, effect.variable)) for r in self.records]
        engine = None
        target = "__effect__"
        if any(inside) and not all(inside):
            _, _, VariableElimination, DiscreteBayesianNetwork, _ = _pgmpy()
            import pandas as pd

            data = {v: self._column(v) for v in self.variables if v != effect.variable}
            data[target] = ["inside" if i else "outside" for i in inside]
            rename = {effect.variable: target}
            model = DiscreteBayesianNetwork(
                [(rename.get(a, a), rename.get(b, b)) for a, b in self.edges])
            model.add_nodes_from(data)
            model.fit(pd.DataFrame(data))
            engine = VariableElimination(model)

        def probability(evidence: Mapping[str, Any]) -> Probability:
            if effect.variable in evidence:
                raise InvalidParameter("the effect cannot also be evidence",
                                       field=f"evidence.{effect.variable}")
            if unseen == "ignore":
                evidence = {v: value for v, value in evidence.items()
                            if self._known(v, value)}
            states = {v: self.state(v, value) for v, value in evidence.items()}
            trials = sum(all(row) for row in zip(
                *([c == s for c in self._column(v)] for v, s in states.items()),
                [True] * len(self.records)))
            if any(s != self.constant[v] for v, s in states.items() if v in self.constant):
                return Probability(0.0, 0)
            if engine is None:
                return Probability(1.0 if inside[0] else 0.0, trials)
            known = {v: s for v, s in states.items() if v in self.variables}
            with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                answer = engine.query([target], evidence=known, show_progress=False)
            value = float(answer.get_value(**{target: "inside"}))
            return Probability(value if np.isfinite(value) else None, trials)

        return probability

    def _inside(self, effect: Effect, value: Any) -> bool:
        if effect.equals is not None:
            return _state(value) == _state(effect.equals)
        if value is None or not _is_number(value):
            return False
        lo = effect.lower if effect.lower is not None else -inf
        hi = effect.upper if effect.upper is not None else inf
        return lo < float(value) < hi


def _value(record: Record, variable: str) -> Any:
    if variable in FIXED:
        return getattr(record, variable)
    if variable in record.features:
        return record.features[variable]
    return record.effects.get(variable)


def _columns(records: Sequence[Record], seed: int) -> tuple[dict, dict, dict]:
    names: list[str] = list(FIXED)
    for r in records:
        for v in [*r.features, *r.effects]:
            if v not in names:
                names.append(v)
    bins, columns = {}, {}
    for name in names:
        raw = [_value(r, name) for r in records]
        if any(v is None for v in raw):
            raise InvalidParameter(f"every record needs a value of {name!r}",
                                   field=f"records.{name}")
        if all(_is_number(v) for v in raw):
            bins[name] = discretise([float(v) for v in raw], seed=seed)
            columns[name] = [bins[name].state(float(v)) for v in raw]
        else:
            columns[name] = [_state(v) for v in raw]
    return names, bins, columns


def learn_network(records: Iterable[Record], *, restarts: int = 20, seed: int = 0,
                  max_indegree: int | None = 3) -> Network:
    """The MDL-best structure found by hill climbing with seeded restarts."""
    records = tuple(records)
    if len(records) < 2:
        raise InvalidParameter("structure learning needs at least two records",
                               field="records")
    if restarts < 0:
        raise InvalidParameter("restarts must be at least 0", field="restarts")
    names, bins, columns = _columns(records, seed)
    variables = {n: tuple(sorted(set(columns[n]))) for n in names if len(set(columns[n])) > 1}
    constant = {n: columns[n][0] for n in names if n not in variables}
    if len(variables) < 2:
        return Network(records, variables, (), 0.0, bins, constant, columns)
    DAG, HillClimbSearch, _, _, BIC = _pgmpy()
    import pandas as pd

    data = pd.DataFrame({n: columns[n] for n in variables})
    score = BIC(data)

    def climb(start):
        search = HillClimbSearch(scoring_method=score, start_dag=start, return_type="dag",
                                 max_indegree=max_indegree, show_progress=False)
        dag = search.fit(data).causal_graph_
        return dag, score.score(dag)

    empty = DAG()
    empty.add_nodes_from(variables)
    best, best_score = climb(empty)
    rng = np.random.default_rng(seed)
    nodes = list(variables)
    for _ in range(restarts):
        start = _random_dag(nodes, rng, DAG, max_indegree)
        dag, s = climb(start)
        if s > best_score + 1e-9:
            best, best_score = dag, s
    edges = tuple(sorted((str(a), str(b)) for a, b in best.edges()))
    return Network(records, variables, edges, float(best_score), bins, constant, columns)


def _random_dag(nodes, rng, DAG, max_indegree):
    """A random DAG: a random order of the nodes, each forward edge with probability 1/2,
    at most ``max_indegree`` parents each."""
    order = [nodes[i] for i in rng.permutation(len(nodes))]
    start = DAG()
    start.add_nodes_from(nodes)
    for j, v in enumerate(order):
        parents = [u for u in order[:j] if rng.random() < 0.5]
        if max_indegree is not None and len(parents) > max_indegree:
            parents = [parents[i] for i in rng.choice(len(parents), max_indegree,
                                                      replace=False)]
        start.add_edges_from((u, v) for u in parents)
    return start


@dataclass(frozen=True)
class Rated:
    """A configuration and its probability of reaching the effect."""

    configuration: Configuration
    probability: Probability


@dataclass(frozen=True)
class Equivalences:
    """The operator's answer: configurations above θ, and every pair of them classified."""

    effect: Effect
    theta: float
    configurations: tuple[Rated, ...]
    above: tuple[Rated, ...]
    pairs: tuple[tuple[int, int, Comparison, Comparison], ...]


def configurations(records: Iterable[Record], continuous: Iterable[str] = ()
                   ) -> list[Configuration]:
    """The distinct observed (actor, action, object) configurations, in first-seen order.

    An object is its discrete features; a ``continuous`` feature (a start position) varies
    from trial to trial and is not part of what the object is: queries marginalise it."""
    skip = set(continuous)
    seen: dict[tuple, Configuration] = {}
    for r in records:
        key = (r.actor, r.action, r.object)
        if key not in seen:
            seen[key] = Configuration(Element(r.actor, r.embodiment), r.action, r.object,
                                      {k: _state(v) for k, v in r.features.items()
                                       if k not in skip})
    return list(seen.values())


def equivalences(network: Network, effect: Effect, *, theta: float = THETA,
                 unavailable: Mapping[str, Iterable[str]] | None = None) -> Equivalences:
    """Every observed configuration's P(effect), those above θ, and their pairs.

    ``unavailable`` maps ``actor``, ``action`` or ``object`` to names left out (a broken
    arm, a missing tool). Each pair is classified from both perspectives.
    """
    if not 0 < theta < 1:
        raise InvalidParameter("theta must be in (0, 1)", field="theta")
    unavailable = {k: set(v) for k, v in (unavailable or {}).items()}
    for key in unavailable:
        if key not in ("actor", "action", "object"):
            raise InvalidParameter("unavailable names actor, action or object",
                                   field=f"unavailable.{key}")
    probability = network.inference(effect)
    rated = []
    for c in configurations(network.records, network.bins):
        if (c.actor.name in unavailable.get("actor", ()) or c.action in
                unavailable.get("action", ()) or c.object in unavailable.get("object", ())):
            continue
        evidence = {"actor": c.actor.name, "action": c.action, **c.features}
        evidence.pop(effect.variable, None)
        rated.append(Rated(c, probability(evidence)))
    above = tuple(r for r in rated if r.probability.above(theta) and r.probability.trials)
    pairs = tuple((i, j,
                   compare(above[i].configuration, above[j].configuration, equivalent=True,
                           perspective="actor"),
                   compare(above[i].configuration, above[j].configuration, equivalent=True,
                           perspective="object"))
                  for i, j in combinations(range(len(above)), 2))
    return Equivalences(effect, theta, tuple(rated), above, pairs)

