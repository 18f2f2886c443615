"""The service's logs: one line per record, JSON by default (``AKG_LOG_FORMAT=text`` for
people), each carrying the id of the request it was written for.

The request id lives in a context variable that :class:`app.middleware.RequestIdMiddleware`
sets for the request's duration; :class:`RequestIdFilter` copies it onto every record
(``request_id``: ``null`` outside a request), so a line written deep in a service, or in
the thread a sync route runs in, names its request. Each request also gets one access
line (logger ``akg.access``: method, path, route, status, duration) from the middleware,
in place of uvicorn's, which runs outside the request's context.
"""

from __future__ import annotations

import logging
from contextvars import ContextVar
from typing import Any

__all__ = ["REQUEST_ID", "RequestIdFilter", "logging_config", "ACCESS"]

REQUEST_ID: ContextVar[str | None] = ContextVar("akg_request_id", default=None)
#: The access log: one record per request, with its fields as attributes.
ACCESS = logging.getLogger("akg.access")

_JSON_FIELDS = "%(asctime)s %(levelname)s %(name)s %(message)s %(request_id)s"
_TEXT = "%(asctime)s %(levelname)-7s %(name)s [%(request_id)s] %(message)s"


class RequestIdFilter(logging.Filter):
    """Sets ``record.request_id`` from the current request (never drops a record)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if not hasattr(record, "request_id"):
            record.request_id = REQUEST_ID.get()
        return True


def logging_config(*, level: str = "info", fmt: str = "json") -> dict[str, Any]:
    """A :func:`logging.config.dictConfig` document for the server: akg's and uvicorn's
    loggers to stderr through one formatter, uvicorn's own access log off."""
    if fmt == "json":
        formatter: dict[str, Any] = {
            "()": "pythonjsonlogger.json.JsonFormatter", "fmt": _JSON_FIELDS,
            "rename_fields": {"asctime": "time", "levelname": "level", "name": "logger"}}
    else:
        formatter = {"format": _TEXT}
    handler = {"class": "logging.StreamHandler", "stream": "ext://sys.stderr",
               "formatter": "akg", "filters": ["request_id"]}
    upper = level.upper()
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "filters": {"request_id": {"()": RequestIdFilter}},
        "formatters": {"akg": formatter},
        "handlers": {"akg": handler},
        "loggers": {
            "akg": {"handlers": ["akg"], "level": upper, "propagate": False},
            "uvicorn": {"handlers": ["akg"], "level": upper, "propagate": False},
            "uvicorn.error": {"level": upper},
            "uvicorn.access": {"handlers": [], "level": "WARNING", "propagate": False},
        },
        "root": {"handlers": ["akg"], "level": "WARNING"},
    }
