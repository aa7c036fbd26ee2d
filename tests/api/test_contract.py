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
from app.services.export import PolicyExportPublic
from tests.contract_fuzz import CHECKS, format_totals, fuzz_lab

API = "/api/v1"
ERROR_BODY = {"$ref": "#/components/schemas/ErrorBody"}
GRASP_REF = "#/components/schemas/GraspId"
OBJECT_REF = "#/components/schemas/ObjectId"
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
    """As the shared components GraspId and ObjectId, which every grasp and object field
    refers to: a generated client has one type for each."""
    components = schema["components"]["schemas"]
    assert components["GraspId"]["type"] == "integer"
    assert (components["GraspId"]["minimum"], components["GraspId"]["maximum"]) == (1, 33)
    assert components["ObjectId"] == {"type": "string", "enum": OBJECTS,
                                      "description": components["ObjectId"]["description"]}
    plan = {p["name"]: p["schema"] for p in schema["paths"][f"{API}/plan"]["get"]["parameters"]}
    assert plan["start"]["$ref"] == GRASP_REF and plan["object"]["$ref"] == OBJECT_REF
    assert "minimum" not in plan["start"] and "enum" not in plan["object"]
    body = components["DemonstrationCreate"]["properties"]
    assert body["object"]["$ref"] == OBJECT_REF
    assert body["sequence"]["items"]["$ref"] == GRASP_REF
    claim = components["ClaimCreate"]["properties"]["object"]
    assert claim["anyOf"][0]["$ref"] == OBJECT_REF and claim["anyOf"][1] == {"type": "null"}
    assert "x-inhand-catalog" not in str(schema)


def test_every_enum_used_twice_is_one_component(schema: dict[str, Any]) -> None:
    """An enum inlined in two places is two enum types in a generated client."""
    inline: dict[tuple[object, ...], list[str]] = {}

    def walk(node: object, where: str) -> None:
        if isinstance(node, dict):
            if "enum" in node and not re.fullmatch(r"/components/schemas/\w+", where):
                inline.setdefault(tuple(node["enum"]), []).append(where)
            for key, value in node.items():
                walk(value, f"{where}/{key}")
        elif isinstance(node, list):
            for index, value in enumerate(node):
                walk(value, f"{where}/{index}")

    walk(schema, "")
    assert all(len(places) == 1 for places in inline.values()), inline
    components = schema["components"]["schemas"]
    for name in ("PolicyName", "PlanOrder", "QueryStrategy", "SkipReason", "TransitionClass",
                 "Role", "ExportFormat", "CameraView"):
        assert components[name]["type"] == "string" and components[name]["enum"], name


def test_every_operation_has_a_short_id_a_person_would_type(schema: dict[str, Any]) -> None:
    ids = [operation["operationId"] for _, _, operation in _operations(schema)]
    assert len(ids) == len(set(ids)), ids
    for name in ids:
        assert re.fullmatch(r"[a-z]+(_[a-z]+){0,2}", name), name
    assert {"plan", "claim_query", "record_demonstration", "retract_demonstration",
            "export_policy", "release_claim", "get_demonstration"} <= set(ids)


def test_every_link_names_an_operation(schema: dict[str, Any]) -> None:
    ids = {operation["operationId"] for _, _, operation in _operations(schema)}
    links = [link for _, _, operation in _operations(schema)
             for answer in operation["responses"].values()
             for link in answer.get("links", {}).values()]
    assert len(links) >= 4 and all(link["operationId"] in ids for link in links), links


def test_every_answer_has_a_schema(schema: dict[str, Any]) -> None:
    """JSON as a model a client parses; CSV as text, PNG and NPZ as bytes."""
    for method, path, operation in _operations(schema):
        for status, answer in operation["responses"].items():
            for media_type, content in answer.get("content", {}).items():
                assert content.get("schema"), (method, path, status, media_type)
                if media_type != "application/json":
                    assert content["schema"]["type"] == "string", (method, path, media_type)
    export = schema["paths"][f"{API}/policy/export"]["get"]["responses"]["200"]["content"]
    assert export["application/json"]["schema"] == {
        "$ref": "#/components/schemas/PolicyExportPublic"}


@pytest.mark.parametrize("policy", ["learned", "robot"])
def test_the_policy_export_is_what_its_schema_says(client: TestClient, policy: str) -> None:
    response = client.get(f"{API}/policy/export", params={"policy": policy})
    assert response.status_code == 200, response.text
    document = PolicyExportPublic.model_validate_json(response.content)
    assert document.selected_policy == policy and document.policy and document.transitions
    assert (document.policy[0].q_robot is not None) == (policy == "robot")


def test_rules_json_schema_can_state_are_in_the_schema(schema: dict[str, Any]) -> None:
    components = schema["components"]["schemas"]
    prior = components["PriorStrengthCreate"]
    assert prior["dependentRequired"] == {"state": ["goal"], "goal": ["state"]}
    state = prior["properties"]["state"]  # a grasp, never null
    assert state["$ref"] == GRASP_REF and set(state) == {"$ref", "title", "description"}
    skip = components["SkipCreate"]
    assert skip["if"] == {"properties": {"reason": {"const": "other"}}}
    assert skip["then"]["required"] == ["notes"] and skip["else"]["required"] == ["subject"]
    assert components["RecognitionCreate"]["properties"]["frames"]["minItems"] == 2
    calibration = components["CalibrationCreate"]["properties"]["grasps"]
    assert calibration["minItems"] == 1 and calibration["uniqueItems"] is True
    assert components["GloveFrame"]["properties"]["q"]["type"] == "array"
    for body in ("RecognitionCreate", "CalibrationCreate"):
        path = f"{API}/recognitions" if body == "RecognitionCreate" else (
            f"{API}/subjects/{{subject}}/calibration")
        request = schema["paths"][path]["post"]["requestBody"]["content"]["application/json"]
        assert request["schema"] == {"$ref": f"#/components/schemas/{body}"}


@pytest.mark.parametrize(("method", "path", "rule"), [
    ("POST", "/demonstrations", "start other than its goal"),
    ("PUT", "/settings", "p_easy > p_complex"),
    ("POST", "/executions", "from != to"),
    ("PUT", "/transitions/{from_grasp}/{to_grasp}", "from != to"),
    ("POST", "/queries/skips", "start != goal"),
    ("POST", "/recognitions", "strictly increase"),
])
def test_rules_beyond_the_schema_are_named_in_the_operation(
        schema: dict[str, Any], method: str, path: str, rule: str) -> None:
    operation = schema["paths"][f"{API}{path}"][method.lower()]
    assert rule in " ".join(operation["description"].split()), operation["description"]
    assert "422" in operation["responses"]


def test_a_prior_strength_takes_state_and_goal_or_neither_never_null(client: TestClient) -> None:
    url = f"{API}/settings/prior-strength"
    for body in ({"object": "ball", "state": None, "goal": None, "prior_strength": 5.0},
                 {"object": "ball", "state": 24, "prior_strength": 5.0}):
        response = client.put(url, json=body)
        assert response.status_code == 422, response.text
        assert response.json()["detail"][0]["loc"][:2] in (["body", "state"], ["body", "goal"])
    assert client.put(url, json={"object": "ball", "prior_strength": 5.0}).status_code == 204
    assert client.put(url, json={"object": "ball", "state": 24, "goal": 27,
                                 "prior_strength": 5.0}).status_code == 204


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
