"""Additions to the OpenAPI document: request bodies that a route reads itself (raw)
rather than through a parameter (the model's schema goes into the components like any
other), and the scope every operation needs (``x-akg-scope``, :mod:`app.auth`)."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from pydantic import BaseModel

from app.auth import SCOPE_EXTENSION, default_scope

__all__ = ["request_body", "document_request_models"]

_REF = "#/components/schemas/{model}"
#: What every operation that looks at the key may answer (app.auth).
_REFUSALS = {"401": "No key, or an unknown or revoked one (WWW-Authenticate: Bearer)",
             "403": "The key lacks the scope (x-akg-scope) or acts as another actor",
             "429": "The key's rate limit (AKG_RATE_LIMIT) is reached (Retry-After)"}
_MODELS: list[type[BaseModel]] = []


def request_body(model: type[BaseModel]) -> dict[str, Any]:
    """``openapi_extra`` for a route whose JSON body is ``model``."""
    _MODELS.append(model)
    return {"requestBody": {"required": True, "content": {"application/json": {
        "schema": {"$ref": _REF.format(model=model.__name__)}}}}}


def document_request_models(app: FastAPI) -> None:
    """Add the models named by :func:`request_body` to the app's OpenAPI components, and
    each operation's scope (its method's default where the route names none)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            for model in _MODELS:
                document = model.model_json_schema(ref_template=_REF)
                for name, definition in document.pop("$defs", {}).items():
                    components.setdefault(name, definition)
                components.setdefault(model.__name__, document)
            for operations in schema.get("paths", {}).values():
                for method, operation in operations.items():
                    scope = operation.setdefault(SCOPE_EXTENSION, default_scope(method))
                    if scope == "public":
                        operation["security"] = []  # no key is looked at
                        continue
                    if scope == "read" and app.state.settings.read_access == "open":
                        operation.setdefault("security", []).append({})  # a key is optional
                    responses = operation.setdefault("responses", {})
                    for code, description in _REFUSALS.items():
                        responses.setdefault(code, {"description": description, "content": {
                            "application/problem+json": {}}})
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
