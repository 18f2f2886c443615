"""Liveness and readiness: is the database reachable, and is its schema at the migrations' head."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import Engine, text
from sqlalchemy.exc import SQLAlchemyError

from app.migrate import migration_state

__all__ = ["Readiness", "check_readiness"]


@dataclass(frozen=True)
class Readiness:
    ready: bool
    database: str
    detail: str
    current: list[str]
    head: list[str]


def check_readiness(*, engine: Engine) -> Readiness:
    backend = engine.dialect.name
    try:
        with engine.connect() as connection:
            connection.execute(text("SELECT 1"))
            current, heads = migration_state(connection)
    except SQLAlchemyError as error:
        return Readiness(False, backend, f"database unreachable: {type(error).__name__}", [], [])
    if current != heads:
        return Readiness(
            False, backend,
            f"schema at {sorted(current) or 'no revision'}, migrations at {sorted(heads)}: "
            "run `akg migrate`.",
            sorted(current), sorted(heads),
        )
    return Readiness(True, backend, "database reachable, migrations at head",
                     sorted(current), sorted(heads))
