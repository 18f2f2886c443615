"""Hypothesis spaces: causal models as products of per-category options.

A causal model allows, per category, a set of values (a bitmask); an unconstrained
category allows every value, so "all values" and "no constraint" are one option and
two models with the same predicate are one model. A model accepts an object when each
category's value is allowed (values OR-ed, categories AND-ed). Every pool akg builds is
a product of per-category option lists (consistency with positive demonstrations is
checked per category), so a space is stored as those lists and a model is a tuple of
option indices: a flat index into ``shape``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import prod

import numpy as np

from learning.universe import Universe

__all__ = ["OptionSpace", "CausalModel"]


@dataclass(frozen=True)
class CausalModel:
    """One model: the allowed values of each constrained category."""

    constraints: dict[str, tuple[str, ...]]

    def logic(self, affordance: str) -> str:
        """Human-readable form: ``(weight=light ∨ weight=medium) ∧ size=small ⇒ carry``."""
        if not self.constraints:
            return f"⊤ ⇒ {affordance}"
        terms = []
        for category, values in self.constraints.items():
            disjunction = " ∨ ".join(f"{category}={v}" for v in values)
            terms.append(f"({disjunction})" if len(values) > 1 else disjunction)
        return " ∧ ".join(terms) + f" ⇒ {affordance}"


@dataclass(frozen=True)
class OptionSpace:
    """The product of per-category option lists over a universe.

    ``options[c]`` lists bitmasks over category ``c``'s values; the full mask (the
    category unconstrained) comes first when present.
    """

    universe: Universe
    options: tuple[tuple[int, ...], ...]
    accept: tuple[np.ndarray, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        accept = []
        for category, masks in zip(self.universe.categories, self.options):
            n = len(category.values)
            bits = np.array([[(mask >> v) & 1 for v in range(n)] for mask in masks], dtype=np.float64)
            accept.append(bits.reshape(len(masks), n))
        object.__setattr__(self, "accept", tuple(accept))

    @classmethod
    def full(cls, universe: Universe) -> "OptionSpace":
        """The space with every category unconstrained: one model that accepts everything."""
        return cls(universe, tuple(((1 << n) - 1,) for n in universe.sizes))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(o) for o in self.options)

    @property
    def size(self) -> int:
        return prod(self.shape)

    def accepts(self, codes: np.ndarray) -> np.ndarray:
        """Acceptance of one encoded object by every model, as a 0/1 float tensor of ``shape``."""
        vectors = [a[:, int(v)] for a, v in zip(self.accept, codes)]
        result = np.ones((), dtype=np.float64)
        for vector in vectors:
            result = np.multiply.outer(result, vector)
        return result.reshape(self.shape)

    def model(self, flat_index: int) -> CausalModel:
        """The model at a flat index into ``shape``."""
        index = np.unravel_index(int(flat_index), self.shape) if self.shape else ()
        constraints = {}
        for category, masks, i in zip(self.universe.categories, self.options, index):
            mask = masks[int(i)]
            n = len(category.values)
            if mask != (1 << n) - 1:
                constraints[category.name] = tuple(
                    category.values[v] for v in range(n) if (mask >> v) & 1)
        return CausalModel(constraints)
