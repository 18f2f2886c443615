"""Who is asking and what they may do: API keys, scopes, the per-key rate limit.

Every route needs one scope. A route names it with ``openapi_extra=needs(...)``; the rest
take the default of their method: reads (``GET``) need ``read``, everything else
``write``. The OpenAPI document shows each operation's scope as ``x-akg-scope``.

============  ==========================================================================
scope         what it allows
============  ==========================================================================
``public``    anyone, always: ``/health``, ``/ready``, the root
``read``      every read, and the POSTs that only compute (predictions, Cypher,
              evaluations); anonymous too while ``read_access`` is ``open`` (default)
``robot``     claim experiments and post their outcomes, as the key's own actor only
``write``     every change except the ``admin`` ones; claims and outcomes as any actor
``admin``     deletes and imports (what can empty or replace the store)
============  ==========================================================================

A key's scopes imply others: ``admin`` gives ``write``; ``write`` gives ``robot`` (for
any actor) and ``read``; ``robot`` gives ``read``.

Keys travel as ``Authorization: Bearer <secret>`` (or ``X-API-Key: <secret>``), never in
URLs. The rate limit (``rate_limit``, e.g. ``100/second``) counts requests per key, or
per client address for requests without one, in each server process.
"""

from __future__ import annotations

import asyncio
import hashlib
import math
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from fastapi import Depends, Request
from fastapi.security import APIKeyHeader, HTTPAuthorizationCredentials, HTTPBearer
from limits import RateLimitItem, parse_many
from limits.storage import MemoryStorage
from limits.strategies import MovingWindowRateLimiter
from starlette.concurrency import run_in_threadpool

from app.exceptions import Forbidden, RateLimited, Unauthenticated
from app.services.keys import find_key, hash_secret
from graph.names import name_key

__all__ = [
    "Scope",
    "Principal",
    "needs",
    "scope_of",
    "authorize",
    "still_valid",
    "identity_of",
    "PrincipalDep",
    "RateLimiter",
    "KeyCache",
    "admit",
    "RateLimitGate",
    "SCOPE_EXTENSION",
]

Scope = Literal["public", "read", "robot", "write", "admin"]
SCOPE_EXTENSION = "x-akg-scope"
_IMPLIED: dict[str, frozenset[str]] = {
    "admin": frozenset({"admin", "write", "robot", "read"}),
    "write": frozenset({"write", "robot", "read"}),
    "robot": frozenset({"robot", "read"}),
    "read": frozenset({"read"}),
}
_READ_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})

bearer = HTTPBearer(auto_error=False, description="An API key from `akg keys create`.")
api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False,
                              description="The same key, for clients that cannot set "
                                          "Authorization.")


def needs(scope: Scope, **openapi_extra: Any) -> dict[str, Any]:
    """``openapi_extra`` of a route that needs ``scope`` rather than its method's default."""
    return {**openapi_extra, SCOPE_EXTENSION: scope}


def default_scope(method: str) -> Scope:
    return "read" if method.upper() in _READ_METHODS else "write"


def scope_of(request: Request) -> Scope:
    route = request.scope.get("route")
    extra = getattr(route, "openapi_extra", None) or {}
    return extra.get(SCOPE_EXTENSION) or default_scope(request.method)


@dataclass(frozen=True)
class Principal:
    """The caller: a key (its id, name, scopes with what they imply, a robot's actor) or
    ``anonymous``."""

    key_id: int | None
    name: str
    scopes: frozenset[str]
    actor: str | None = None

    def may(self, scope: Scope) -> bool:
        return scope == "public" or scope in self.scopes

    def ensure_acts_as(self, actor: str) -> None:
        """A robot key acts only as its own actor; ``write`` keys as anyone."""
        if "write" in self.scopes:
            return
        if self.actor is None or name_key(actor) != name_key(self.actor):
            raise Forbidden(f"The key {self.name!r} acts only as the actor "
                            f"{self.actor!r}, not {actor!r}.", field="actor")

    def idempotency_key(self, key: str | None) -> str | None:
        """The stored form of a client's Idempotency-Key: the same string from two keys
        names two requests, so one robot cannot replay (or block) another's."""
        if key is None or self.key_id is None:
            return key
        return hashlib.sha256(f"{self.key_id}:{key}".encode()).hexdigest()

    @property
    def rate_identity(self) -> str:
        return f"key:{self.key_id}"


def _granted(scopes: list[str]) -> frozenset[str]:
    return frozenset().union(*(_IMPLIED[s] for s in scopes if s in _IMPLIED))


class RateLimiter:
    """Requests per identity (a key, or an address) within moving windows, in memory."""

    def __init__(self, rule: str) -> None:
        self.items: list[RateLimitItem] = parse_many(rule) if rule.strip() else []
        self._limiter = MovingWindowRateLimiter(MemoryStorage())

    def check(self, identity: str) -> None:
        for item in self.items:
            if not self._limiter.hit(item, identity):
                raise self._refusal(item, identity)

    def refusal(self, identity: str) -> RateLimited | None:
        """The refusal ``identity`` would get now, without counting a request."""
        for item in self.items:
            if not self._limiter.test(item, identity):
                return self._refusal(item, identity)
        return None

    def _refusal(self, item: RateLimitItem, identity: str) -> RateLimited:
        reset = self._limiter.get_window_stats(item, identity).reset_time
        return RateLimited(f"At most {item} per key (or per address without a key).",
                           retry_after=max(1, math.ceil(reset - time.time())))


async def _pause(state) -> None:
    """Hold a refusal for ``rate_limit_delay_ms``: a client that retries in a loop waits
    for each answer, so it slows down, and an idle coroutine costs the server nothing."""
    delay = state.settings.rate_limit_delay_ms
    if delay:
        await asyncio.sleep(delay / 1000)


class RateLimitGate:
    """ASGI middleware: a request whose key this process knows (its key cache) and which
    is over its rate limit is refused here, before routing, body and dependencies, so a
    flood costs the server as little as it can. Everything else goes on to
    :func:`admit` (:class:`app.auth_gate.GatedRoute`), which counts it. ``/health`` and
    ``/ready`` are never refused."""

    _OPEN = frozenset({"/health", "/ready"})

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] == "http" and scope["path"] not in self._OPEN:
            refusal = self._refusal(scope)
            if refusal is not None:
                from app.errors import problem

                await _pause(scope["app"].state)
                response = problem(429, refusal.title, refusal.detail, slug=refusal.slug,
                                   field=refusal.field, request=Request(scope),
                                   headers=refusal.headers)
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)

    @staticmethod
    def _refusal(scope) -> RateLimited | None:
        secret = _header_secret(scope)
        if not secret:
            return None
        state = scope["app"].state
        known, principal = state.key_cache.get(hash_secret(secret))
        if not known or principal is None:
            return None
        return state.rate_limiter.refusal(principal.rate_identity)


class KeyCache:
    """Recent answers of the key store, by the secret's hash, for ``seconds``: a robot's
    every request (and a flood's) is not a query. A revoked key is refused by every
    process within ``seconds``; 0 looks every key up each time."""

    def __init__(self, seconds: float, size: int = 10_000) -> None:
        self.seconds, self.size = seconds, size
        self._entries: OrderedDict[str, tuple[float, Principal | None]] = OrderedDict()

    def get(self, digest: str) -> tuple[bool, Principal | None]:
        entry = self._entries.get(digest)
        if entry is None or entry[0] < time.monotonic():
            return False, None
        return True, entry[1]

    def was_valid(self, digest: str) -> bool:
        """Whether this key was valid when last looked up (however long ago): a lookup
        that a flood from its address would otherwise be refused is made for it."""
        entry = self._entries.get(digest)
        return entry is not None and entry[1] is not None

    def put(self, digest: str, principal: Principal | None) -> None:
        if self.seconds <= 0:
            return
        self._entries[digest] = (time.monotonic() + self.seconds, principal)
        self._entries.move_to_end(digest)
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)


def _looked_up(state, secret: str) -> Principal | None:
    with state.sessionmaker() as session:
        key = find_key(session, secret)
        if key is None:
            return None
        return Principal(key_id=key.id, name=key.name, scopes=_granted(key.scopes),
                         actor=key.actor.name if key.actor is not None else None)


async def _authenticate(request: Request, secret: str | None) -> Principal:
    state = request.app.state
    if secret is None:
        scopes = frozenset({"read"}) if state.settings.read_access == "open" else frozenset()
        return Principal(key_id=None, name="anonymous", scopes=scopes)
    digest = hash_secret(secret)
    known, principal = state.key_cache.get(digest)
    if not known:
        principal = await run_in_threadpool(_looked_up, state, secret)
        state.key_cache.put(digest, principal)
    if principal is None:
        raise Unauthenticated("This API key is unknown or revoked.")
    return principal


async def still_valid(request: Request) -> bool:
    """Whether the key a request (a long one: an event stream) was made with is still
    valid: the key cache's answer, looked up again once it is older than
    ``key_cache_seconds``, so a revoked key is refused within that time."""
    secret = _header_secret(request.scope)
    if secret is None:
        return True
    try:
        await _authenticate(request, secret)
    except Unauthenticated:
        return False
    return True


def _header_secret(scope) -> str | None:
    """The key a request carries (``Authorization: Bearer`` first, else ``X-API-Key``)."""
    secret = None
    for name, value in scope["headers"]:
        if name == b"authorization" and value[:7].lower() == b"bearer ":
            secret = value[7:].strip().decode("latin-1")
        elif name == b"x-api-key" and secret is None:
            secret = value.strip().decode("latin-1")
    return secret or None


def address_of(request: Request) -> str:
    """The identity a caller without a known key is counted by: its address."""
    return f"address:{request.client.host if request.client else '-'}"


def identity_of(request: Request, principal: Principal) -> str:
    """Whom a request counts against: its key, or its address without one."""
    return principal.rate_identity if principal.key_id is not None else address_of(request)


async def admit(request: Request, needed: Scope) -> Principal:
    """Identify the caller, count it against the rate limit and check ``needed``: the
    principal, or Unauthenticated / Forbidden / RateLimited (after its pause). It runs on
    the event loop (a known key costs no thread and no query), so a flood's refusals are
    cheap. A key the cache does not know is looked up only while the caller's address is
    under its limit, and an unknown one counts against that address: a flood of made-up
    keys is limited like a flood without one."""
    state = request.app.state
    if needed == "public":
        return Principal(key_id=None, name="anonymous", scopes=frozenset())
    address = address_of(request)
    try:
        secret = _header_secret(request.scope)
        if secret is None:
            principal = await _authenticate(request, None)
            state.rate_limiter.check(address)
        else:
            digest = hash_secret(secret)
            known, _ = state.key_cache.get(digest)
            if (not known and not state.key_cache.was_valid(digest)
                    and (refusal := state.rate_limiter.refusal(address)) is not None):
                raise refusal  # a key never seen, from an address over its limit
            try:
                principal = await _authenticate(request, secret)
            except Unauthenticated:
                state.rate_limiter.check(address)
                raise
            state.rate_limiter.check(principal.rate_identity)
    except RateLimited:
        await _pause(state)
        raise
    if not principal.may(needed):
        if principal.key_id is None:
            raise Unauthenticated(f"This operation needs an API key with the {needed!r} "
                                  "scope (Authorization: Bearer <key>).")
        raise Forbidden(f"The key {principal.name!r} lacks the {needed!r} scope this "
                        "operation needs.", field="Authorization", needed=needed)
    return principal


async def authorize(
    request: Request,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)] = None,
    header: Annotated[str | None, Depends(api_key_header)] = None,
) -> Principal:
    """The app-wide dependency: the principal :class:`app.auth_gate.GatedRoute` admitted
    before the body was read (``request.state.principal``), or, on a route of another
    class, admitted here. ``credentials`` and ``header`` declare the schemes in OpenAPI."""
    principal = getattr(request.state, "principal", None)
    if principal is None:
        principal = await admit(request, scope_of(request))
        request.state.principal = principal
    return principal


def current_principal(request: Request) -> Principal:
    return request.state.principal


PrincipalDep = Annotated[Principal, Depends(current_principal)]
