"""Embodiment-relative values and the attributes they follow from.

``size``, ``weight``, ``height``, ``base`` and ``top`` are relative to the PR2's embodiment
(paper 001, Fig. 6): where an object comes with the attributes a rule needs
(:data:`sim.embodiment.EMBODIED`), its value is derived from them. A value the client gives
must agree with the derivation, unless the client names its category in ``overrides``:
then the given value is kept, now and when the attributes change later. A value that
contradicts the attributes is refused (:class:`graph.errors.ContradictsAttributes`, 422),
naming the value, the derived one and the rule. Object create and update, bulk, environment
files and ``load-data``, and ad-hoc predictions all come here.

A schema whose category of that name does not hold the value a rule gives (a study's
``weight`` of light and heavy only) is not on the PR2's scale: nothing is derived for it.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from typing import Any

from graph.errors import ContradictsAttributes, InvalidReference
from sim.embodiment import EMBODIED, derivations

__all__ = ["settled", "resettled", "checked_overrides"]

#: ``{category name: its value names}`` of the schema.
Schema = Mapping[str, Collection[str]]
#: The categories (besides the attributes) the derivations read.
INPUTS = ("shape", "concavity")


def checked_overrides(overrides: Sequence[str], properties: Mapping[str, str],
                      categories: Collection[str], *, field: str = "overrides") -> list[str]:
    """``overrides`` without repeats, each an embodiment-relative category of the schema
    that ``properties`` gives a value for; else :class:`InvalidReference` naming it."""
    known = set(categories)
    out: list[str] = []
    for i, name in enumerate(overrides):
        if name not in EMBODIED or name not in known:
            raise InvalidReference(
                f"{name!r} is not a category derived from attributes; overrides may name "
                f"{', '.join(c for c in EMBODIED if c in known)}.", field=f"{field}.{i}")
        if name not in properties:
            raise InvalidReference(
                f"overrides names {name!r} but properties gives no {name} value to keep.",
                field=f"{field}.{i}")
        if name not in out:
            out.append(name)
    return out


def _refuse(name: str, given: str, derived: str, rule: str, field: str) -> ContradictsAttributes:
    return ContradictsAttributes(
        f"{name} {given!r} contradicts the attributes, which make it {derived!r} for the PR2 "
        f"({rule}). Give {derived!r}, leave {name} out to have it derived, or name {name!r} in "
        f"overrides to keep {given!r}.",
        field=f"{field}.{name}", value=given, derived=derived, rule=rule)


def _on_scale(schema: Schema, properties: Mapping[str, str],
              attributes: Mapping[str, Any] | None):
    for name, found in derivations(properties, attributes, schema).items():
        if found.value in schema[name]:
            yield name, found


def settled(properties: Mapping[str, str], attributes: Mapping[str, Any] | None,
            schema: Schema, overrides: Sequence[str] = (), *,
            field: str = "properties") -> dict[str, str]:
    """``properties`` with every embodiment-relative value the attributes decide: derived
    where left out, checked where given (kept against them only when overridden)."""
    out = dict(properties)
    for name, found in _on_scale(schema, properties, attributes):
        if name not in out:
            out[name] = found.value
        elif out[name] != found.value and found.decided and name not in overrides:
            raise _refuse(name, out[name], found.value, found.rule, field)
    return out


def resettled(stored: Mapping[str, str], stored_overrides: Sequence[str],
              changes: Mapping[str, str], attributes: Mapping[str, Any] | None,
              attributes_changed: bool, overrides: Sequence[str] | None,
              schema: Schema, *, field: str = "properties"
              ) -> tuple[dict[str, str], list[str]]:
    """The values an update writes and the overrides the object keeps.

    ``changes`` are checked against the attributes the object will have; the values it
    does not give are derived again when what they follow from changed (``shape``,
    ``concavity``, the attributes), except the overridden ones. ``overrides`` (None: keep
    the stored ones) replaces the stored list.
    """
    merged = {**stored, **changes}
    kept = list(stored_overrides) if overrides is None else checked_overrides(
        overrides, merged, schema)
    inputs_changed = attributes_changed or any(c in changes for c in INPUTS)
    # a derivation reads shape and concavity: derive from the state the update leaves, with
    # the derived values the update does not give or keep set aside
    basis = {c: v for c, v in merged.items()
             if c in changes or c in kept or c not in EMBODIED}
    writes = dict(changes)
    for name, found in _on_scale(schema, basis, attributes):
        if name in kept:
            continue
        if name in changes:
            if changes[name] != found.value and found.decided:
                raise _refuse(name, changes[name], found.value, found.rule, field)
        elif inputs_changed and stored.get(name) != found.value:
            writes[name] = found.value
    return writes, kept
