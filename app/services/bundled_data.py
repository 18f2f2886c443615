"""Loading the bundled data (``data/``) into the graph: idempotent, in one transaction.

Loading creates what is missing and keeps what exists (matched by name, in any case and
normalisation as everywhere, and by ``external_id`` for demonstrations), so running it
twice changes nothing and edits made through the API are never overwritten.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from collections.abc import Callable
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.agents import ActorKind
from app.schemas.evaluation import LabelIn
from app.schemas.objects import ObjectAttributes
from app.services.evaluation import resolve_labels
from app.services.embodied_values import checked_overrides
from app.services.evidence import evidence_changed
from app.services.objects import with_derived
from graph.errors import GraphError, InvalidReference
from graph.models import Action, Actor, Affordance, Environment, GroundTruth, Object
from graph.names import name_key
from graph.repositories import actions as action_repo
from graph.repositories import agents as agent_repo
from graph.repositories import environments as environment_repo
from graph.repositories import objects as object_repo
from graph.repositories import property_schema as schema_repo
from graph.repositories.common import get_node_by_name
from graph.repositories.ground_truth import label_of
from sim.embodiment import derivations

__all__ = ["BundledDataError", "LoadReport", "load_bundled_data"]

#: ``{"property categories": {"created": 8, "kept": 0}, ...}``
LoadReport = dict[str, Counter[str]]


class BundledDataError(Exception):
    """A bundled file is missing or does not fit the schema; names the file and field."""


class _File(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Category(_File):
    name: str
    ordinal: bool = False
    description: str = ""
    values: list[str] = Field(min_length=1)
    #: The value objects already in a database get when this category is added to it
    #: (a bundled object then gets its own value from its file).
    default_value: str | None = None


class _Schema(_File):
    description: str = ""
    categories: list[_Category]


class _Affordance(_File):
    name: str
    roles: list[str]
    description: str = ""
    presupposes: str | None = None


class _Affordances(_File):
    affordances: list[_Affordance]


class _Actor(_File):
    name: str
    kind: ActorKind
    embodiment: str = ""


class _Actors(_File):
    actors: list[_Actor]


class _Object(_File):
    name: str
    properties: dict[str, str]
    attributes: ObjectAttributes
    overrides: list[str] = []


class _Environment(_File):
    name: str
    description: str = ""
    objects: list[_Object]


class _Demonstration(_File):
    id: str
    affordance: str
    tool: str
    affected: str | None = None


class _Demonstrations(_File):
    environment: str
    actor: str
    demonstrations: list[_Demonstration]


F = TypeVar("F", bound=_File)


def _read(path: Path, model: type[F]) -> F:
    try:
        return model.model_validate(json.loads(path.read_text(encoding="utf-8")))
    except FileNotFoundError as error:
        raise BundledDataError(f"{path}: missing") from error
    except (json.JSONDecodeError, ValidationError) as error:
        raise BundledDataError(f"{path}: {error}") from error


def _load_schema(session: Session, doc: _Schema, report: LoadReport) -> set[str]:
    """Create the categories that are missing; the names of those created."""
    existing = {c.name_key for c in schema_repo.list_categories(session)}
    created = set()
    for position, category in enumerate(doc.categories):
        if name_key(category.name) in existing:
            report["property categories"]["kept"] += 1
            continue
        schema_repo.create_category(
            session, name=category.name, ordinal=category.ordinal,
            description=category.description, position=position, values=category.values,
            default_value=category.default_value,
        )
        created.add(category.name)
        report["property categories"]["created"] += 1
    return created


def _exists(session: Session, model: type, **where: Any) -> bool:
    stmt = select(model.id).filter_by(**where).limit(1)
    return session.scalars(stmt).first() is not None


def _load_environment(session: Session, doc: _Environment, report: LoadReport,
                      new_categories: set[str] = frozenset()) -> None:
    """Create the environment and its objects that are missing. A kept object gets its
    file's value of each category this load added (it held the category's default, which
    nobody can have edited yet); nothing else of a kept object changes."""
    environment = session.scalars(
        select(Environment).filter_by(name_key=name_key(doc.name))).one_or_none()
    if environment is None:
        environment = environment_repo.create_environment(
            session, name=doc.name, description=doc.description)
        report["environments"]["created"] += 1
    else:
        report["environments"]["kept"] += 1
    index = schema_repo.load_schema_index(session)
    for i, obj in enumerate(doc.objects):
        kept = session.scalars(select(Object).filter_by(
            environment_id=environment.id, name_key=name_key(obj.name))).one_or_none()
        if kept is not None:
            report["objects"]["kept"] += 1
            added = {c: v for c, v in obj.properties.items() if c in new_categories}
            if added:
                try:
                    values = index.resolve(added, complete=False)
                except InvalidReference as error:
                    raise error.at(f"objects.{i}")
                object_repo.update_object(session, kept, values=values)
            continue
        try:
            overrides = checked_overrides(obj.overrides, obj.properties, index.categories)
            values = index.resolve(with_derived(index, obj.properties,
                                                obj.attributes.as_document(), overrides),
                                   complete=True)
        except InvalidReference as error:
            raise error.at(f"objects.{i}")
        object_repo.create_object(
            session, environment=environment, name=obj.name, values=values,
            attributes=obj.attributes.as_document(), overrides=overrides,
        )
        report["objects"]["created"] += 1


def _load_demonstrations(session: Session, doc: _Demonstrations, report: LoadReport) -> None:
    environment = get_node_by_name(session, Environment, doc.environment, field="environment")
    actor = get_node_by_name(session, Actor, doc.actor, field="actor")

    for i, demo in enumerate(doc.demonstrations):
        if _exists(session, Action, external_id=demo.id):
            report["demonstrations"]["kept"] += 1
            continue
        at = f"demonstrations.{i}"
        action_repo.create_action(
            session,
            affordance=get_node_by_name(session, Affordance, demo.affordance,
                                        field=f"{at}.affordance"),
            actor=actor,
            tool=object_repo.object_by_name(session, environment, demo.tool, f"{at}.tool"),
            affected=(object_repo.object_by_name(session, environment, demo.affected,
                                                 f"{at}.affected") if demo.affected else None),
            environment=environment,
            source="demonstration",
            success=True,
            external_id=demo.id,
        )
        report["demonstrations"]["created"] += 1


def _load_named(session: Session, model: type, items: list[Any], counts: Counter[str],
                create: Callable[[Any], object]) -> None:
    for item in items:
        if _exists(session, model, name_key=name_key(item.name)):
            counts["kept"] += 1
        else:
            create(item)
            counts["created"] += 1


def _derive_added(session: Session, new_categories: set[str]) -> None:
    """Objects already stored get the derived categories this load added (``base``,
    ``top``) from their own shape and attributes instead of the category's default;
    bundled objects then get their file's value."""
    if not new_categories:
        return
    index = schema_repo.load_schema_index(session)
    for obj in session.scalars(select(Object)):
        held = {c: v for c, v in object_repo.properties_of(obj).items()
                if c not in new_categories}
        derived = {c: found.value for c, found in
                   derivations(held, obj.attributes, new_categories).items()
                   if found.value in index.values[c]}
        if derived:
            object_repo.update_object(session, obj, values=index.resolve(derived,
                                                                          complete=False))


def _load_all(session: Session, data_dir: Path, report: LoadReport) -> None:
    new_categories = _load_schema(session, _read(data_dir / "property_schema.json", _Schema),
                                  report)
    _load_named(
        session, Affordance, _read(data_dir / "affordances.json", _Affordances).affordances,
        report["affordances"],
        lambda a: agent_repo.create_affordance(
            session, name=a.name, roles=a.roles, description=a.description,
            presupposes=a.presupposes),
    )
    _load_named(
        session, Actor, _read(data_dir / "actors.json", _Actors).actors, report["actors"],
        lambda a: agent_repo.create_actor(
            session, name=a.name, kind=a.kind, embodiment=a.embodiment),
    )
    _derive_added(session, new_categories)
    for path in sorted((data_dir / "environments").glob("*.json")):
        _with_file(path, lambda: _load_environment(session, _read(path, _Environment), report,
                                                   new_categories))
    for path in sorted((data_dir / "demonstrations").glob("*.json")):
        _with_file(path, lambda: _load_demonstrations(
            session, _read(path, _Demonstrations), report))
    for path in sorted((data_dir / "ground_truth").glob("*.json")):
        _with_file(path, lambda: _load_ground_truth(session, _read(path, _GroundTruth), report))


class _GroundTruth(_File):
    environment: str
    source: str = "akg calibrate"
    trials: int = Field(1, ge=1)
    pose_noise_m: float = Field(0.0, ge=0)
    seed: int = 0
    #: Calibrated on a seeded sample of this many ordered pairs (akg generate-rooms).
    sampled_pairs: int | None = Field(None, ge=1)
    labels: list[LabelIn]


def _load_ground_truth(session: Session, doc: _GroundTruth, report: LoadReport) -> None:
    environment = get_node_by_name(session, Environment, doc.environment, field="environment")
    for affordance, tool, affected, item in resolve_labels(session, environment, doc.labels):
        row = label_of(session, affordance, tool, affected)
        if row is not None:
            # A recalibrated file replaces what an earlier file loaded; labels written by
            # users (another source) are theirs and kept.
            if row.source == doc.source and (row.label, row.rate) != (item.label, item.rate):
                row.label, row.rate = item.label, item.rate
                report["ground truth"]["updated"] += 1
            else:
                report["ground truth"]["kept"] += 1
            continue
        session.add(GroundTruth(affordance_id=affordance.id, tool_id=tool.id,
                                affected_id=affected.id if affected else None,
                                label=item.label, rate=item.rate, source=doc.source))
        report["ground truth"]["created"] += 1
    session.flush()


def _with_file(path: Path, step: Callable[[], None]) -> None:
    try:
        step()
    except GraphError as error:
        raise BundledDataError(f"{path}: {error.field or '-'}: {error.detail}") from error


def load_bundled_data(*, session: Session, data_dir: Path) -> LoadReport:
    """Load schema, affordances, actors, environments, demonstrations and calibrated ground
    truth (``ground_truth/*.json``); commit once.

    Raises
    ------
    BundledDataError
        When a file is missing or malformed; nothing is written then.
    """
    report: LoadReport = {name: Counter(created=0, updated=0, kept=0) for name in (
        "property categories", "affordances", "actors", "environments", "objects",
        "demonstrations", "ground truth")}
    try:
        _load_all(session, data_dir, report)
        if report["demonstrations"]["created"]:
            # Hypotheses already generated follow the new demonstrations.
            evidence_changed(session=session,
                             affordance_ids=[a.id for a in agent_repo.all_affordances(session)])
    except GraphError as error:
        session.rollback()
        raise BundledDataError(f"{data_dir}: {error.field or '-'}: {error.detail}") from error
    except BaseException:
        session.rollback()
        raise
    session.commit()
    return report
