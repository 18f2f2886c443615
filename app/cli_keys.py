"""``akg keys``: create, list and revoke API keys in the store (AKG_DATABASE_URL), and the
laptop's local admin key (``akg keys local``, run by ``make run``)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, Optional

import typer

__all__ = ["keys"]

keys = typer.Typer(help="API keys: create (the secret is shown once), list, revoke.",
                   no_args_is_help=True)


@contextmanager
def _session() -> Iterator:
    from app.config import get_settings
    from graph.db import make_engine, make_sessionmaker

    engine = make_engine(get_settings().database_url)
    try:
        with make_sessionmaker(engine, immediate=True)() as session:
            yield session
    finally:
        engine.dispose()


def _failed(error: Exception) -> typer.Exit:
    typer.echo(f"error: {getattr(error, 'detail', error)}", err=True)
    return typer.Exit(code=1)


def _row(key) -> dict:
    return {"name": key.name, "prefix": key.prefix, "scopes": key.scopes,
            "actor": key.actor.name if key.actor is not None else None,
            "created_at": key.created_at.isoformat(),
            "revoked_at": key.revoked_at.isoformat() if key.revoked_at else None}


@keys.command()
def create(
    name: Annotated[str, typer.Argument(help="A name for the key (never reused).")],
    scope: Annotated[list[str], typer.Option(
        "--scope", help="read, write, robot or admin; repeatable.")],
    actor: Annotated[Optional[str], typer.Option(
        help="The actor a robot key acts as (required with --scope robot).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Create a key and print its secret: it is shown once and stored only as a hash."""
    from app.exceptions import AppError
    from app.services.keys import create_key
    from graph.errors import GraphError

    with _session() as session:
        try:
            issued = create_key(session=session, name=name, scopes=scope, actor=actor)
        except (AppError, GraphError) as error:
            raise _failed(error) from error
        row = _row(issued.key)
    if as_json:
        typer.echo(json.dumps({**row, "secret": issued.secret}))
        return
    typer.echo(f"created key {row['name']!r} ({', '.join(row['scopes'])}"
               f"{', as ' + row['actor'] if row['actor'] else ''}); its secret, shown once:")
    typer.echo(issued.secret)


@keys.command("list")
def list_(
    include_revoked: Annotated[bool, typer.Option("--all", help="Also revoked keys.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """List keys (never their secrets)."""
    from app.services.keys import list_keys

    with _session() as session:
        rows = [_row(k) for k in list_keys(session=session, include_revoked=include_revoked)]
    if as_json:
        typer.echo(json.dumps(rows, indent=1))
        return
    typer.echo(f"{'name':<24} {'prefix':<13} {'scopes':<18} {'actor':<16} {'revoked'}")
    for row in rows:
        typer.echo(f"{row['name']:<24} {row['prefix']:<13} {','.join(row['scopes']):<18} "
                   f"{row['actor'] or '':<16} {row['revoked_at'] or ''}")


@keys.command()
def revoke(name: Annotated[str, typer.Argument(help="The key's name.")]) -> None:
    """Revoke a key: every server refuses it from its next request on."""
    from app.services.keys import revoke_key
    from graph.errors import GraphError

    with _session() as session:
        try:
            key = revoke_key(session=session, name=name)
        except GraphError as error:
            raise _failed(error) from error
        typer.echo(f"revoked {key.name!r} at {key.revoked_at.isoformat()}")


@keys.command()
def local() -> None:
    """Make sure the laptop's admin key exists (in AKG_LOCAL_KEY_FILE) and print it."""
    from app.config import get_settings
    from app.services.keys import ensure_local_key

    path = get_settings().local_key_file
    with _session() as session:
        secret, made = ensure_local_key(session=session, path=path)
    typer.echo(f"{'created' if made else 'using'} the local admin key in {path}:", err=True)
    typer.echo(secret)
    typer.echo("(the akg HTTP commands use it; send it as 'Authorization: Bearer <key>'; "
               "the dashboard asks for it before changes)", err=True)
