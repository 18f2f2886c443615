"""The property universe: categories with ordered values, objects encoded as value indices,
and the derived relational properties of a (tool, affected) pair."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from learning.errors import MissingCategory, UnknownValue

__all__ = ["Category", "Universe", "RELATIONS"]

#: Values of a relational property: the tool's value is smaller than, equal to, or
#: larger than the affected object's, in an ordinal category's order.
RELATIONS = ("smaller", "equal", "larger")


@dataclass(frozen=True)
class Category:
    """A property category; an ordinal one lists its values in order."""

    name: str
    values: tuple[str, ...]
    ordinal: bool = False

    def __post_init__(self) -> None:
        if not self.values or len(set(self.values)) != len(self.values):
            raise UnknownValue(f"category {self.name!r} needs distinct values", field=self.name)
        if len(self.values) > 63:
            raise UnknownValue(f"category {self.name!r} has more than 63 values", field=self.name)


@dataclass(frozen=True)
class Universe:
    """An ordered list of categories; objects are vectors of value indices over it."""

    categories: tuple[Category, ...]
    _index: dict[str, tuple[int, dict[str, int]]] = field(
        init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        names = [c.name for c in self.categories]
        if len(set(names)) != len(names):
            raise UnknownValue("a universe needs distinct category names", field="categories")
        object.__setattr__(self, "_index", {
            c.name: (i, {v: j for j, v in enumerate(c.values)})
            for i, c in enumerate(self.categories)})

    @classmethod
    def of(cls, spec: Mapping[str, Sequence[str]], ordinal: Sequence[str] = ()) -> "Universe":
        """``Universe.of({"size": ["small", "large"], ...}, ordinal=["size"])``."""
        return cls(tuple(Category(name, tuple(values), name in ordinal)
                         for name, values in spec.items()))

    @property
    def sizes(self) -> tuple[int, ...]:
        return tuple(len(c.values) for c in self.categories)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.categories)

    @property
    def n_values(self) -> int:
        return sum(self.sizes)

    def encode(self, properties: Mapping[str, str], *, field: str = "object") -> np.ndarray:
        """``{category: value}`` to a vector of value indices; every category is required."""
        for name in properties:
            if name not in self._index:
                raise UnknownValue(f"unknown category {name!r}", field=f"{field}.{name}")
        codes = np.empty(len(self.categories), dtype=np.int64)
        for name, (i, values) in self._index.items():
            if name not in properties:
                raise MissingCategory(f"no value for category {name!r}", field=f"{field}.{name}")
            value = properties[name]
            if value not in values:
                raise UnknownValue(
                    f"{value!r} is not a value of {name!r} (allowed: {', '.join(values)})",
                    field=f"{field}.{name}")
            codes[i] = values[value]
        return codes

    def encode_many(self, objects: Sequence[Mapping[str, str]], *, field: str = "objects") -> np.ndarray:
        """Encode objects into an ``(n, categories)`` array."""
        if not objects:
            return np.empty((0, len(self.categories)), dtype=np.int64)
        lookups = [(name, values) for name, (_, values) in self._index.items()]
        n = len(lookups)
        try:  # the common case, every object valid, in one pass
            rows = [[values[o[name]] for name, values in lookups] for o in objects]
            valid = all(len(o) == n for o in objects)
        except (KeyError, TypeError):
            valid = False
        if not valid:  # encode names the first problem
            return np.stack([self.encode(o, field=f"{field}.{i}") for i, o in enumerate(objects)])
        return np.array(rows, dtype=np.int64).reshape(len(objects), n)

    def decode(self, codes: Sequence[int]) -> dict[str, str]:
        return {c.name: c.values[int(k)] for c, k in zip(self.categories, codes)}

    def relational(self) -> "Universe":
        """The universe of relations: one category ``<name>`` per ordinal category."""
        return Universe(tuple(Category(c.name, RELATIONS, True)
                              for c in self.categories if c.ordinal))

    def relate(self, tools: np.ndarray, affected: np.ndarray) -> np.ndarray:
        """Relation codes of pairs: 0 smaller, 1 equal, 2 larger per ordinal category.

        ``tools`` and ``affected`` are ``(n, categories)`` (or broadcastable) code arrays.
        """
        ordinal = [i for i, c in enumerate(self.categories) if c.ordinal]
        t = np.asarray(tools)[..., ordinal]
        a = np.asarray(affected)[..., ordinal]
        return (np.sign(t - a) + 1).astype(np.int64)

