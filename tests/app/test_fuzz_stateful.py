"""Stateful fuzzing (issue 16, test 8): schemathesis chains operations along the links it
infers from the OpenAPI document (what one response creates, the next request names), with
an admin key, on each backend. No sequence gets a server error; every error is a problem,
every success matches the documented schema. ``AKG_FUZZ_STATEFUL_EXAMPLES`` sets how many
sequences (100 by default)."""

from __future__ import annotations

import os

import pytest
import schemathesis
from hypothesis import HealthCheck, Phase, settings

from tests.factories import PROBLEM_JSON

pytestmark = [pytest.mark.fuzz, pytest.mark.dialect, pytest.mark.sim]


def test_sequences_of_calls_get_no_server_error_and_match_the_schema(app, admin_key, connection,
                                                                   capsys):
    schema = schemathesis.openapi.from_asgi("/openapi.json", app).exclude(path="/events")
    calls: list[tuple[str, int]] = []

    class Workflow(schema.as_state_machine()):
        # Each scenario starts from the same store (the bundled data): what one scenario
        # wrote is rolled back to a savepoint, so a failing one replays as it ran.
        def setup(self):
            self.savepoint = connection.begin_nested()

        def teardown(self):
            if self.savepoint.is_active:
                self.savepoint.rollback()

        def get_call_kwargs(self, case):
            return {"headers": {"Authorization": f"Bearer {admin_key}"}}

        def validate_response(self, response, case, additional_checks=None, **kwargs):
            calls.append((f"{case.method} {case.path}", response.status_code))
            assert response.status_code < 500, (case.method, case.formatted_path,
                                                response.text[:500])
            assert response.status_code not in (401, 403), response.text
            if response.status_code >= 400:
                assert response.headers["content-type"][0].startswith(PROBLEM_JSON)
                body = response.json()
                assert body["status"] == response.status_code and body["detail"]
            else:
                case.validate_response(response)

    links = sum(1 for _ in Workflow.bundles) if hasattr(Workflow, "bundles") else None
    examples = int(os.environ.get("AKG_FUZZ_STATEFUL_EXAMPLES", 100))
    Workflow.run(settings=settings(max_examples=examples, stateful_step_count=8, deadline=None,
                                   database=None, derandomize=True,
                                   phases=[Phase.explicit, Phase.generate],
                                   suppress_health_check=list(HealthCheck)))
    succeeded = sum(1 for _, code in calls if code < 400)
    chained = len({op for op, code in calls if code < 400 and "{" in op})
    with capsys.disabled():
        print(f"\nstateful fuzzing: {len(calls)} calls in sequences ({succeeded} succeeded; "
              f"{chained} operations on a path id reached with a real one); "
              f"{links if links is not None else '?'} link bundles; 0 server errors")
    assert calls and chained > 0
