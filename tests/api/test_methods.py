"""A method a path does not take is a 405 whose Allow header lists the schema's methods of the
path, whatever the path's parameters, the token or the pages behind the API."""

from __future__ import annotations

from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.api.contract import api_routes, path_methods
from app.config import Settings
from app.main import create_app

API = "/api/v1"
METHODS = ("GET", "POST", "PUT", "DELETE", "PATCH", "OPTIONS", "HEAD", "TRACE")
#: A value for each path parameter that is not a real record (routing must not care).
EXAMPLES = {"demonstration_id": "7", "token_id": "7", "from_grasp": "24", "to_grasp": "14",
            "grasp_id": "24", "object_id": "ball", "start": "24", "goal": "14",
            "session": "s1", "subject": "S 1/a"}


def _paths(client: TestClient) -> dict[str, set[str]]:
    schema: dict[str, Any] = client.get("/openapi.json").json()
    return {path: {method.upper() for method in item} for path, item in schema["paths"].items()}


def test_every_method_a_path_lacks_is_a_405_naming_those_it_takes(
        anonymous_client: TestClient) -> None:
    for path, declared in _paths(anonymous_client).items():
        url = path.format(**EXAMPLES)
        allowed = ", ".join(sorted(declared))
        for method in sorted(set(METHODS) - declared):
            response = anonymous_client.request(method, url)
            assert response.status_code == 405, (method, url, response.text)
            assert response.headers["allow"] == allowed, (method, url)
            if method != "HEAD":
                detail = response.json()["detail"][0]
                assert detail["type"] == "method_not_allowed" and allowed in detail["msg"]


@pytest.mark.parametrize(("method", "path", "allowed"), [
    ("DELETE", "/demonstrations/export.csv", "GET"),  # not /demonstrations/{demonstration_id}
    ("GET", "/demonstrations/batch", "POST"),
    ("GET", "/queries/claim", "POST"),
    ("OPTIONS", "/demonstrations", "GET, POST"),  # not the pages' "GET, HEAD"
    ("PATCH", "/subjects/S1/calibration", "DELETE, GET, POST"),
])
def test_the_concrete_path_decides_before_a_templated_one(
        anonymous_client: TestClient, method: str, path: str, allowed: str) -> None:
    response = anonymous_client.request(method, f"{API}{path}")
    assert (response.status_code, response.headers.get("allow")) == (405, allowed)


def test_the_methods_a_path_takes_still_reach_it(client: TestClient) -> None:
    assert client.get(f"{API}/demonstrations/export.csv").headers["content-type"].startswith(
        "text/csv")
    assert client.get(f"{API}/demonstrations/7").status_code == 404  # the route's own answer
    assert client.get(f"{API}/no-such-thing").status_code == 404
    assert client.get("/").status_code == 200


def test_routing_tries_concrete_paths_before_the_templated_ones_matching_them(
        settings: Settings) -> None:
    """AllowedMethods decides as OpenAPI does (concrete first); the router must reach the same
    route for the methods the path takes, so the concrete one comes first in the app."""
    app = create_app(settings)
    order = [route.path_format for route in api_routes(app)]
    paths = path_methods(app)
    for concrete in (p for p in paths if "{" not in p.path):
        for templated in (p for p in paths if "{" in p.path):
            if templated.pattern.match(concrete.path):
                assert order.index(concrete.path) < order.index(templated.path), (
                    concrete.path, templated.path)


def test_a_cors_preflight_is_answered_by_the_cors_middleware(database_url: str) -> None:
    lab = Settings(database_url=database_url, viewer_port=0,
                   cors_origins=["http://lab.example"])
    with TestClient(create_app(lab)) as client:
        response = client.options(f"{API}/demonstrations", headers={
            "Origin": "http://lab.example", "Access-Control-Request-Method": "POST"})
    assert response.status_code == 200
    assert response.headers["access-control-allow-origin"] == "http://lab.example"
