"""The served OpenAPI document is a contract: every status and constraint is in it, and
schemathesis, from outside against a real `inhand serve`, finds nothing it does not keep."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from tests.contract_fuzz import CHECKS, format_totals, fuzz_lab

API = "/api/v1"
ERROR_BODY = {"$ref": "#/components/schemas/ErrorBody"}
OBJECTS = ["key", "mug_handle", "mug_body", "pen", "phone", "ball", "ladle", "book", "bottle"]


@pytest.fixture
def schema(client: TestClient) -> dict[str, Any]:
    return client.get("/openapi.json").json()


def _operations(schema: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    return [(method.upper(), path, operation) for path, item in schema["paths"].items()
            for method, operation in item.items()]


def test_every_error_status_has_the_one_error_body(schema: dict[str, Any]) -> None:
    for method, path, operation in _operations(schema):
        errors = {int(s): r for s, r in operation["responses"].items() if int(s) >= 400}
        assert 422 in errors, (method, path)
        for status, answer in errors.items():
            assert answer["content"] == {"application/json": {"schema": ERROR_BODY}}, (
                method, path, status)
            assert answer["description"], (method, path, status)
    assert "HTTPValidationError" not in schema["components"]["schemas"]


def test_statuses_follow_what_each_operation_needs(schema: dict[str, Any]) -> None:
    """A role check is a 403, any token a 401, a body a 413, the route's own (404, 409...)."""
    responses = {(m, p): set(map(int, o["responses"])) for m, p, o in _operations(schema)}
    assert responses[("POST", f"{API}/demonstrations")] >= {201, 401, 403, 409, 413, 422, 503}
    assert responses[("DELETE", f"{API}/demonstrations/{{demonstration_id}}")] >= {
        401, 403, 404, 409}
    assert responses[("DELETE", f"{API}/tokens/{{token_id}}")] >= {401, 403, 404, 409}
    assert responses[("POST", f"{API}/viewer/sessions")] >= {404}
    assert 403 not in responses[("GET", f"{API}/plan")]
    assert 413 not in responses[("GET", f"{API}/plan")]
    assert responses[("POST", f"{API}/recognitions")] >= {413, 415}


def test_tokens_are_declared_and_optional_only_on_open_reads(schema: dict[str, Any]) -> None:
    assert schema["components"]["securitySchemes"]["token"]["scheme"] == "bearer"
    security = {(m, p): o.get("security") for m, p, o in _operations(schema)}
    assert security[("GET", f"{API}/plan")] == [{"token": []}, {}]
    assert security[("POST", f"{API}/demonstrations")] == [{"token": []}]
    assert security[("GET", f"{API}/demonstrations")] == [{"token": []}]


def test_reads_closed_to_anonymous_require_the_token(database_url: str) -> None:
    closed = Settings(database_url=database_url, viewer_port=0, read_access="token")
    with TestClient(create_app(closed)) as client:
        schema = client.get("/openapi.json").json()
    assert schema["paths"][f"{API}/plan"]["get"]["security"] == [{"token": []}]


def test_grasp_and_object_ids_come_from_the_catalog(schema: dict[str, Any]) -> None:
    plan = {p["name"]: p["schema"] for p in schema["paths"][f"{API}/plan"]["get"]["parameters"]}
    assert (plan["start"]["minimum"], plan["start"]["maximum"]) == (1, 33)
    assert plan["object"]["enum"] == OBJECTS
    body = schema["components"]["schemas"]["DemonstrationCreate"]["properties"]
    assert body["object"]["enum"] == OBJECTS
    assert (body["sequence"]["items"]["minimum"], body["sequence"]["items"]["maximum"]) == (1, 33)
    claim = schema["components"]["schemas"]["ClaimCreate"]["properties"]["object"]
    assert claim["anyOf"][0]["enum"] == OBJECTS and claim["anyOf"][1] == {"type": "null"}
    assert "x-inhand-catalog" not in str(schema)


def test_settings_ranges_are_in_the_schema(schema: dict[str, Any]) -> None:
    settings = schema["components"]["schemas"]["HyperparametersUpdate"]
    fields = {name: value["anyOf"][0] for name, value in settings["properties"].items()}
    assert (fields["horizon"]["minimum"], fields["horizon"]["maximum"]) == (1, 8)
    assert fields["p_easy"]["exclusiveMinimum"] == 0 and fields["p_easy"]["maximum"] == 1
    assert fields["p_impossible"]["maximum"] == 0
    assert "p_easy > p_complex" in settings["description"]


@pytest.mark.parametrize("path", ["/demonstrations", "/demonstrations/batch"])
def test_the_idempotency_key_header_states_what_is_accepted(schema: dict[str, Any],
                                                           path: str) -> None:
    header = next(p for p in schema["paths"][f"{API}{path}"]["post"]["parameters"]
                  if p["name"] == "idempotency-key")
    key = header["schema"]["anyOf"][0]
    assert (key["minLength"], key["maxLength"]) == (1, 128)
    assert re.fullmatch(key["pattern"], "7f3c-9a1e_KEY.1")
    for refused in (" ", " key", "key ", "k\x7fey", "k\xa0ey", "k\xadey"):
        assert not re.match(key["pattern"], refused), repr(refused)


@pytest.mark.parametrize("key", ["k" * 129, "k\xa0ey", "k\xadey", "k\x85ey"])
def test_a_key_the_schema_refuses_is_a_422_naming_the_header(client: TestClient,
                                                             key: str) -> None:
    response = client.post(f"{API}/demonstrations",
                           headers={"Idempotency-Key": key.encode("latin-1")},
                           json={"object": "ball", "sequence": [24, 14, 27], "subject": "S1"})
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == ["header", "idempotency-key"]
    assert client.get(f"{API}/demonstrations").json()["total"] == 0


def test_a_key_with_latin_1_letters_is_accepted(client: TestClient) -> None:
    response = client.post(f"{API}/demonstrations",
                           headers={"Idempotency-Key": "clé ü-1".encode("latin-1")},
                           json={"object": "ball", "sequence": [24, 14, 27], "subject": "S1"})
    assert response.status_code == 201, response.text


@pytest.mark.parametrize("query", [{"created_from": "0.5"}, {"created_before": "1700000000"},
                                   {"include_retracted": "yes"}, {"include_retracted": "1"},
                                   {"created_before": "0001-01-01T00:00:00+00:01"},
                                   {"object": "spoon"}])
def test_list_filters_are_strict(client: TestClient, query: dict[str, str]) -> None:
    response = client.get(f"{API}/demonstrations", params=query)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == ["query", next(iter(query))]


def test_unknown_objects_in_other_listings_are_refused(client: TestClient) -> None:
    for path in ("/demonstrations/export.csv", "/executions", "/progress/subjects"):
        response = client.get(f"{API}{path}", params={"object": "spoon"})
        assert response.status_code == 422, path
        assert "allowed: " in response.json()["detail"][0]["msg"], path


def test_a_body_that_is_not_utf8_is_a_422_in_the_one_shape(client: TestClient) -> None:
    response = client.put(f"{API}/settings", content=b'{"p_easy": "\xff"}',
                          headers={"Content-Type": "application/json"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body"]


def test_unknown_paths_answer_in_the_one_shape(client: TestClient) -> None:
    response = client.get(f"{API}/no-such-thing")
    assert response.status_code == 404 and response.json()["detail"][0]["msg"] == "Not Found"


@pytest.mark.slow
def test_schemathesis_finds_nothing_against_a_real_server(tmp_path: Path) -> None:
    """Bounded for CI (a few minutes); `make fuzz` is the long run."""
    run = fuzz_lab(tmp_path, max_examples=5, seed=1)
    assert run.returncode == 0, run.output[-20000:]
    assert run.cases > 1000, run.output[-2000:]
    judged = {check for checks in run.checks.values() for check in checks}
    assert judged >= set(CHECKS), format_totals(run.checks)
    assert set(run.checks) >= {"coverage", "fuzzing", "stateful"}, format_totals(run.checks)
