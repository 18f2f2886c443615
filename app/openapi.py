"""OpenAPI documentation of request bodies that a route reads itself (raw) rather than
through a parameter: the model's schema goes into the components like any other."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from pydantic import BaseModel

__all__ = ["request_body", "document_request_models"]

_REF = "#/components/schemas/{model}"
_MODELS: list[type[BaseModel]] = []


def request_body(model: type[BaseModel]) -> dict[str, Any]:
    """``openapi_extra`` for a route whose JSON body is ``model``."""
    _MODELS.append(model)
    return {"requestBody": {"required": True, "content": {"application/json": {
        "schema": {"$ref": _REF.format(model=model.__name__)}}}}}


def document_request_models(app: FastAPI) -> None:
    """Add the models named by :func:`request_body` to the app's OpenAPI components."""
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
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
