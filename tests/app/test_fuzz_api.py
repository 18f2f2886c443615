"""Property-based fuzzing of every operation in the OpenAPI document (schemathesis).

Valid (positive) and invalid (negative) requests alike must never get a 5xx; every
error is problem+json, and every success matches the documented response schema.

The examples are derandomised (a fixed seed from each test's name: every run sends the
same requests, so a failure found once is found again without an example database);
``AKG_FUZZ_EXAMPLES`` sets how many per operation and mode (8 in ``make test``; 25 or more
for a deeper run).
"""

from __future__ import annotations

import copy
import os

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

from app.config import Settings
from app.main import create_app
from tests.factories import PROBLEM_JSON

pytestmark = [pytest.mark.fuzz, pytest.mark.dialect, pytest.mark.sim]

# The OpenAPI document, made once (FastAPI takes half a second to make it): the tests' apps
# (tests/conftest.py) are built with the same settings but for the database, which the
# document does not depend on, and are handed it. No database is opened here.
_RAW = create_app(Settings(database_url="sqlite://", rate_limit="")).openapi()
_DOCUMENT = schemathesis.openapi.from_dict(copy.deepcopy(_RAW))
# The event stream never ends unless asked to; tests/app/test_learning_api.py covers it.
STREAMS = {"GET /events"}
_OPERATIONS = [result.ok() for result in _DOCUMENT.get_all_operations()
               if result.ok().label not in STREAMS]
EXAMPLES = int(os.environ.get("AKG_FUZZ_EXAMPLES", 8))
POSITIVE, NEGATIVE = schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE
# An operation without parameters or body has no invalid request to generate.
CASES = [(op.label, POSITIVE) for op in _OPERATIONS] + [
    (op.label, NEGATIVE) for op in _OPERATIONS
    if op.definition.raw.get("parameters") or op.definition.raw.get("requestBody")]


@pytest.mark.parametrize("label, mode", CASES, ids=[f"{label} {mode.value}" for label, mode in CASES])
def test_no_request_gets_a_server_error(app, admin_key, label, mode):
    app.openapi_schema = copy.deepcopy(_RAW)
    operation = schemathesis.openapi.from_asgi("/openapi.json", app).find_operation_by_label(label)

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    def check(case):
        # with an admin key: every operation is let through to its validation and service
        response = case.call(headers={"Authorization": f"Bearer {admin_key}"})
        assert response.status_code < 500, (case.method, case.formatted_path, response.text)
        assert response.status_code not in (401, 403), response.text  # the key may do anything
        if response.status_code >= 400:
            assert response.headers["content-type"][0].startswith(PROBLEM_JSON), response.text
            body = response.json()
            assert body["status"] == response.status_code and body["detail"]
        elif mode == POSITIVE:
            case.validate_response(response)

    check()
