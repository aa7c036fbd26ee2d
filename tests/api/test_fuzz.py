"""Property-based fuzzing of every operation in the app's own OpenAPI schema, in-process (ASGI):
valid and invalid requests alike never get a 5xx, and every answer matches its documented schema
and media type. Examples are bounded and derandomised, so a run is short and repeatable."""

from __future__ import annotations

from pathlib import Path

import pytest
import schemathesis
from fastapi import FastAPI
from hypothesis import HealthCheck, settings
from schemathesis import Case, CheckContext, Response
from schemathesis.specs.openapi.checks import content_type_conformance, response_schema_conformance

from app.config import Settings
from app.main import create_app

#: The schema does not depend on the database; each operation's test gets its own lab below.
schema = schemathesis.openapi.from_dict(create_app(Settings(viewer_port=0)).openapi())

#: Operations that answer 503 on purpose while the 3D viewer is off (as in these tests).
VIEWER_SESSIONS = "/api/v1/viewer/sessions"


def no_server_error(_ctx: CheckContext, response: Response, case: Case) -> bool:
    """No 5xx, except the viewer's documented 503 when the lab runs without it."""
    viewer_off = response.status_code == 503 and case.path.startswith(VIEWER_SESSIONS)
    assert response.status_code < 500 or viewer_off, (
        f"{case.method} {case.formatted_path} answered {response.status_code}: "
        f"{response.text[:500]}")
    return True


@pytest.fixture
def app(database_url: str, tmp_path: Path) -> FastAPI:
    """The app on a fresh lab (thumbnails rendered into the test's directory)."""
    return create_app(Settings(database_url=database_url, viewer_port=0, cache_dir=tmp_path))


@schema.parametrize()
@settings(max_examples=10, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.filter_too_much, HealthCheck.data_too_large])
def test_no_server_error_and_every_answer_matches_its_schema(
    case: Case, app: FastAPI, admin_token: str
) -> None:
    case.call_and_validate(app=app, headers={"Authorization": f"Bearer {admin_token}"},
                           checks=[no_server_error, response_schema_conformance,
                                   content_type_conformance])
