"""The service's own exception tree, rooted at :class:`AppError`: states of the workflow
that are neither graph errors (a missing node, a duplicate name) nor learning errors
(an empty pool), such as missing demonstrations or a reused idempotency key.

Each class carries its HTTP status and problem type; :mod:`app.errors` maps the root once.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AppError",
    "NoDemonstrations",
    "IdempotencyConflict",
    "EvidenceConflict",
    "InvalidSetting",
    "TooManyRuns",
    "TooManyClaims",
    "TooManyStreams",
    "StreamsFull",
    "BodyTooDeep",
    "BodyTooLarge",
    "Unauthenticated",
    "Forbidden",
    "RateLimited",
    "LimitExceeded",
]


class AppError(Exception):
    """Root of the service's own errors; ``field`` names the offending input."""

    status = 400
    slug = "bad-request"
    title = "Bad request"

    def __init__(self, detail: str, *, field: str | None = None, **extra: Any) -> None:
        super().__init__(detail)
        self.detail = detail
        self.field = field
        self.extra = extra
        self.headers: dict[str, str] | None = None


class NoDemonstrations(AppError):
    """Hypotheses cannot be generated (or kept) for an affordance without demonstrations."""

    status, slug, title = 409, "no-demonstrations", "No demonstrations"


class IdempotencyConflict(AppError):
    """The Idempotency-Key was used before with a different request."""

    status, slug, title = 422, "idempotency-conflict", "Idempotency-Key reused"


class EvidenceConflict(AppError):
    """A change to recorded evidence that cannot be applied as asked (the message says how
    to make the correction instead)."""

    status, slug, title = 409, "evidence-conflict", "Evidence conflict"


class InvalidSetting(AppError):
    """A run or request setting outside what its executor or strategy accepts."""

    status, slug, title = 422, "invalid-setting", "Invalid setting"


class TooManyRuns(AppError):
    """As many learning runs are active as ``max_active_runs`` allows (each is a worker
    process); answered 429 with ``Retry-After`` and the ids of the active runs."""

    status, slug, title = 429, "too-many-runs", "Too many runs"

    def __init__(self, detail: str, *, active: list[int], retry_after: int = 30) -> None:
        super().__init__(detail, field="runs", active=active)
        self.active = active
        self.retry_after = retry_after
        self.headers = {"Retry-After": str(retry_after)}


class TooManyClaims(AppError):
    """The actor already holds ``max_claims_per_actor`` experiments under unexpired leases;
    answered 429 with ``Retry-After`` (when the first of them runs out) and their ids."""

    status, slug, title = 429, "too-many-claims", "Too many claims"

    def __init__(self, detail: str, *, held: list[int], retry_after: int) -> None:
        super().__init__(detail, field="actor", held=held)
        self.headers = {"Retry-After": str(retry_after)}


class TooManyStreams(AppError):
    """This client (a key, or an address without one) has as many event streams open as
    ``max_event_streams_per_client`` allows; answered 429 with ``Retry-After``."""

    status, slug, title = 429, "too-many-streams", "Too many event streams"

    def __init__(self, detail: str, *, retry_after: int = 5) -> None:
        super().__init__(detail, field="events")
        self.headers = {"Retry-After": str(retry_after)}


class StreamsFull(AppError):
    """This server process has ``max_event_streams`` streams open; answered 503 with
    ``Retry-After`` (another process, or a later try, may have room)."""

    status, slug, title = 503, "streams-full", "No room for another event stream"

    def __init__(self, detail: str, *, retry_after: int = 5) -> None:
        super().__init__(detail, field="events")
        self.headers = {"Retry-After": str(retry_after)}


class BodyTooDeep(AppError):
    """A JSON body nests lists and objects deeper than ``MAX_JSON_DEPTH``."""

    status, slug, title = 422, "too-deep", "Invalid request"

    def __init__(self, detail: str) -> None:
        super().__init__(detail, field="body")


class BodyTooLarge(AppError):
    """A body above the size a caller without a key may send."""

    status, slug, title = 413, "too-large", "Request too large"

    def __init__(self, detail: str) -> None:
        super().__init__(detail, field="body")


class Unauthenticated(AppError):
    """The operation needs an API key and none (or an unknown or revoked one) was sent."""

    status, slug, title = 401, "unauthenticated", "API key needed"

    def __init__(self, detail: str) -> None:
        super().__init__(detail, field="Authorization")
        self.headers = {"WWW-Authenticate": 'Bearer realm="akg"'}


class Forbidden(AppError):
    """The key is valid but its scopes do not allow this operation (or this actor)."""

    status, slug, title = 403, "forbidden", "Not allowed for this key"


class RateLimited(AppError):
    """This key (or address, without a key) sent more requests than ``rate_limit`` allows."""

    status, slug, title = 429, "rate-limited", "Too many requests"

    def __init__(self, detail: str, *, retry_after: int) -> None:
        super().__init__(detail, field="Authorization")
        self.headers = {"Retry-After": str(retry_after)}


class LimitExceeded(AppError):
    """A request asks for more than a limit setting allows (items in a batch, a page's
    size); the detail names the setting."""

    status, slug, title = 422, "limit-exceeded", "Over a limit"
