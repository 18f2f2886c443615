"""API keys: create (the secret is shown once), list, revoke, look up by secret, and the
local admin key that ``make run`` prints on a laptop.

A secret is ``akg_`` and 43 random URL-safe characters (256 bits): the store keeps only
its SHA-256. A slow password hash would add nothing against guessing a 256-bit secret
and would cost every request its time.
"""

from __future__ import annotations

import hashlib
import os
import secrets
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.orm import Session

from app.exceptions import InvalidSetting
from graph.errors import DuplicateNode, NodeNotFound
from graph.models import SCOPES, Actor, ApiKey
from graph.repositories import keys as repo
from graph.repositories.common import get_node_by_name
from graph.types import utcnow

__all__ = [
    "SECRET_PREFIX",
    "LOCAL_KEY_NAME",
    "IssuedKey",
    "hash_secret",
    "create_key",
    "list_keys",
    "revoke_key",
    "find_key",
    "ensure_local_key",
]

SECRET_PREFIX = "akg_"
#: The name of the admin key ``akg keys local`` keeps for a laptop's own use.
LOCAL_KEY_NAME = "local-admin"


@dataclass(frozen=True)
class IssuedKey:
    """A key just created: ``secret`` exists only here, never in the store."""

    key: ApiKey
    secret: str


def hash_secret(secret: str) -> str:
    return hashlib.sha256(secret.encode()).hexdigest()


def _checked_scopes(scopes: list[str], actor: str | None) -> list[str]:
    unknown = sorted(set(scopes) - set(SCOPES))
    if not scopes or unknown:
        raise InvalidSetting(f"Scopes are some of {', '.join(SCOPES)}; got "
                             f"{', '.join(unknown) or 'none'}.", field="scopes")
    if "robot" in scopes and actor is None:
        raise InvalidSetting("A robot key acts as one actor: name it.", field="actor")
    if actor is not None and "robot" not in scopes:
        raise InvalidSetting("Only a robot key is bound to an actor.", field="actor")
    return [scope for scope in SCOPES if scope in scopes]


def create_key(*, session: Session, name: str, scopes: list[str],
               actor: str | None = None) -> IssuedKey:
    """A new key; raises :class:`DuplicateNode` if a key (even revoked) has this name."""
    scopes = _checked_scopes(scopes, actor)
    if repo.key_by_name(session, name) is not None:
        raise DuplicateNode(f"A key named {name!r} exists (names are never reused).",
                            field="name")
    who = get_node_by_name(session, Actor, actor, field="actor") if actor else None
    secret = SECRET_PREFIX + secrets.token_urlsafe(32)
    key = ApiKey(name=name, prefix=secret[:12], secret_hash=hash_secret(secret),
                 scopes=scopes, actor=who)
    session.add(key)
    session.commit()
    return IssuedKey(key=key, secret=secret)


def list_keys(*, session: Session, include_revoked: bool = False) -> list[ApiKey]:
    return list(repo.list_keys(session, include_revoked=include_revoked))


def revoke_key(*, session: Session, name: str) -> ApiKey:
    """Revoke a key by name (again: no change)."""
    key = repo.key_by_name(session, name)
    if key is None:
        raise NodeNotFound(f"No API key named {name!r}.", field="name", name=name)
    if key.revoked_at is None:
        key.revoked_at = utcnow()
        session.commit()
    return key


def find_key(session: Session, secret: str) -> ApiKey | None:
    """The live key whose secret this is, or None (unknown or revoked)."""
    if not secret.startswith(SECRET_PREFIX):
        return None
    key = repo.key_by_hash(session, hash_secret(secret))
    return key if key is not None and key.revoked_at is None else None


def ensure_local_key(*, session: Session, path: Path) -> tuple[str, bool]:
    """The secret of the local admin key kept in ``path`` (mode 0600), made if the file is
    missing or names no live key of this store; returns (secret, whether it was made)."""
    if path.exists():
        secret = path.read_text().strip()
        if find_key(session, secret) is not None:
            return secret, False
    old = repo.key_by_name(session, LOCAL_KEY_NAME)
    name = LOCAL_KEY_NAME
    if old is not None:  # its secret is lost (another store's file, or deleted): retire it
        if old.revoked_at is None:
            old.revoked_at = utcnow()
        name = f"{LOCAL_KEY_NAME}-{secrets.token_hex(3)}"
    issued = create_key(session=session, name=name, scopes=["admin"])
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(descriptor, "w") as file:
        file.write(issued.secret + "\n")
    return issued.secret, True
