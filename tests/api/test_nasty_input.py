"""Hand-picked hostile input: every bad request is a 4xx naming the field and stores nothing;
hostile but valid text is stored verbatim and only ever returned inside JSON."""

from __future__ import annotations

import csv
import importlib
import io
import json
import pkgutil
from typing import Any

import pytest
from fastapi.routing import APIRoute
from fastapi.testclient import TestClient

import app.api.routes
from app.api.strict_json import StrictJsonRoute
from app.db.engine import session_scope
from app.errors import InvalidInput
from app.services.lab.cache import lab_cache
from app.services.limits import MAX_NAME_LENGTH, MAX_TEXT_LENGTH
from app.services.recording import demonstrations

API = "/api/v1"
DEMOS = f"{API}/demonstrations"
VALID = {"object": "ball", "sequence": [24, 14, 27], "subject": "S1"}
HUGE = 10**30
#: Larger than any id column holds (PostgreSQL `integer`).
BEYOND_INT4 = 2**31


def _lab(client: TestClient) -> tuple[int, int, int]:
    """Demonstrations stored, model revision and tokens: what a refused write must not move."""
    return (
        client.get(DEMOS).json()["total"],
        client.get(f"{API}/healthz").json()["revision"],
        len(client.get(f"{API}/tokens").json()),
    )


def _assert_refused(response: Any, location: tuple[str | int, ...]) -> None:
    """A 4xx whose detail names `location` (FastAPI's and the services' shape alike)."""
    assert 400 <= response.status_code < 500, f"{response.status_code}: {response.text[:300]}"
    assert response.headers["content-type"].startswith("application/json")
    detail = response.json()["detail"]
    assert any(tuple(d["loc"][: len(location)]) == location for d in detail), detail


@pytest.mark.parametrize(
    ("body", "location"),
    [
        pytest.param(
            {**VALID, "sequence": list(range(1, 34)) * 3000},
            ("body", "sequence"),
            id="sequence-99000-items",
        ),
        pytest.param(
            {**VALID, "sequence": list(range(1, 34)) * 2},
            ("body", "sequence"),
            id="sequence-66-items",
        ),
        pytest.param(
            {**VALID, "sequence": list(range(1, 13))},
            ("body", "sequence"),
            id="sequence-beyond-horizon",
        ),
        pytest.param({**VALID, "sequence": []}, ("body", "sequence"), id="sequence-empty"),
        pytest.param(
            {**VALID, "sequence": "22-24-29"}, ("body", "sequence"), id="sequence-as-text"
        ),
        pytest.param({**VALID, "sequence": [-1, 24]}, ("body", "sequence", 0), id="grasp-negative"),
        pytest.param({**VALID, "sequence": [0, 24]}, ("body", "sequence", 0), id="grasp-zero"),
        # 24.0 is an integer to JSON Schema (and accepted); a boolean or a string is not.
        pytest.param({**VALID, "sequence": [True, 14]}, ("body", "sequence", 0), id="grasp-bool"),
        pytest.param({**VALID, "sequence": ["24", 14]}, ("body", "sequence", 0),
                     id="grasp-string"),
        pytest.param(
            {**VALID, "sequence": [24, 14.5]}, ("body", "sequence", 1), id="grasp-float-14.5"
        ),
        pytest.param({**VALID, "sequence": [24, HUGE]}, ("body", "sequence", 1), id="grasp-huge"),
        pytest.param(
            {**VALID, "sequence": [24, -HUGE]}, ("body", "sequence", 1), id="grasp-huge-negative"
        ),
        pytest.param({**VALID, "sequence": ["24", 14]}, ("body", "sequence", 0), id="grasp-string"),
        pytest.param({**VALID, "sequence": [True, 14]}, ("body", "sequence", 0), id="grasp-bool"),
        pytest.param({**VALID, "sequence": [24, None]}, ("body", "sequence", 1), id="grasp-null"),
        pytest.param({**VALID, "subject": "S" * 129}, ("body", "subject"), id="subject-129-chars"),
        pytest.param(
            {**VALID, "subject": "漢" * 100_000}, ("body", "subject"), id="subject-100k-chars"
        ),
        pytest.param({**VALID, "subject": "   "}, ("body", "subject"), id="subject-blank"),
        pytest.param({**VALID, "subject": "S\x001"}, ("body", "subject"), id="subject-nul"),
        pytest.param(
            {**VALID, "subject": "S\x1b[31m1"}, ("body", "subject"), id="subject-escape-sequence"
        ),
        pytest.param({**VALID, "subject": 123}, ("body", "subject"), id="subject-number"),
        pytest.param({**VALID, "notes": "a\x00b"}, ("body", "notes"), id="notes-nul"),
        pytest.param(
            {**VALID, "operator": "\x7f" * 2000}, ("body", "operator"), id="operator-del-chars"
        ),
        pytest.param(
            {**VALID, "object": "ball'; DROP TABLE demonstrations; --"},
            ("body", "object"),
            id="object-sql",
        ),
        pytest.param(
            {**VALID, "object": "<script>alert(1)</script>"}, ("body", "object"), id="object-script"
        ),
        pytest.param({**VALID, "object": "b" * 10_000}, ("body", "object"), id="object-10k-chars"),
        pytest.param({**VALID, "role": "admin"}, ("body", "role"), id="unknown-field"),
        pytest.param(
            {"sequence": [24, 14], "subject": "S1"}, ("body", "object"), id="object-missing"
        ),
    ],
)
def test_a_bad_demonstration_is_refused_naming_the_field(
    client: TestClient, body: dict[str, Any], location: tuple[str | int, ...]
) -> None:
    before = _lab(client)
    _assert_refused(client.post(DEMOS, json=body), location)
    assert _lab(client) == before


JSON = {"Content-Type": "application/json"}


@pytest.mark.parametrize(
    ("content", "headers", "location"),
    [
        pytest.param(
            b'{"object": "ball", "object": "pen", "sequence": [24, 14], "subject": "S1"}',
            JSON,
            ("body", "object"),
            id="duplicate-object",
        ),
        pytest.param(
            b'{"object": "ball", "sequence": [24, 14], "subject": "S1", "subject": "S2"}',
            JSON,
            ("body", "subject"),
            id="duplicate-subject",
        ),
        pytest.param(
            b'{"object": "ball", "sequence": [24, 14], "subject": "\\ud800"}',
            JSON,
            ("body", "subject"),
            id="lone-surrogate",
        ),
        pytest.param(
            b'{"object": "ball", "sequence": [24, NaN], "subject": "S1"}',
            JSON,
            ("body", "sequence", 1),
            id="nan-grasp",
        ),
        pytest.param(
            b'{"object": "ball", "sequence": [24, 1e400], "subject": "S1"}',
            JSON,
            ("body", "sequence", 1),
            id="overflowing-float-grasp",
        ),
        pytest.param(
            json.dumps(VALID).encode(), {"Content-Type": "text/plain"}, ("body",), id="text-plain"
        ),
        pytest.param(
            b"object=ball&sequence=24&sequence=14&subject=S1",
            {"Content-Type": "application/x-www-form-urlencoded"},
            ("body",),
            id="form-urlencoded",
        ),
        pytest.param(
            b'--b\r\nContent-Disposition: form-data; name="object"\r\n\r\nball\r\n--b--\r\n',
            {"Content-Type": "multipart/form-data; boundary=b"},
            ("body",),
            id="multipart",
        ),
        pytest.param(
            json.dumps(VALID).encode(), {"Content-Type": "application/xml"}, ("body",), id="xml"
        ),
        pytest.param(
            b'{"object": "ball", "sequence": [24, 14], "subject": "S1"',
            JSON,
            ("body",),
            id="truncated-json",
        ),
        pytest.param(b"\xff\xfe\x00{", JSON, ("body",), id="invalid-utf8"),
        pytest.param(b"", JSON, ("body",), id="empty-body"),
        pytest.param(b"[1, 2]", JSON, ("body",), id="json-array"),
        pytest.param(
            b'{"object": "ball", "sequence": [24, 14], "subject": "S1"} {"again": 1}',
            JSON,
            ("body",),
            id="two-documents",
        ),
    ],
)
def test_a_malformed_body_is_refused_naming_the_field(
    client: TestClient,
    content: bytes,
    headers: dict[str, str],
    location: tuple[str | int, ...],
) -> None:
    before = _lab(client)
    _assert_refused(client.post(DEMOS, content=content, headers=headers), location)
    assert _lab(client) == before


def test_a_body_over_the_size_limit_is_refused_unread(client: TestClient) -> None:
    before = _lab(client)
    response = client.post(DEMOS, json={**VALID, "notes": "x" * 2_000_000})
    assert response.status_code == 413, response.text
    assert _lab(client) == before


@pytest.mark.parametrize(
    ("method", "path", "payload", "location"),
    [
        pytest.param(
            "PUT", f"{API}/settings", b'{"p_easy": NaN}', ("body", "p_easy"), id="settings-nan"
        ),
        pytest.param(
            "PUT",
            f"{API}/settings",
            b'{"prior_strength": 1e400}',
            ("body", "prior_strength"),
            id="settings-inf",
        ),
        pytest.param(
            "PUT",
            f"{API}/settings",
            b'{"prior_strength": -Infinity}',
            ("body", "prior_strength"),
            id="settings-minus-infinity",
        ),
        pytest.param(  # 2.0 is an integer to JSON Schema, 2.5 is not
            "PUT", f"{API}/settings", b'{"horizon": 2.5}', ("body", "horizon"), id="horizon-float"
        ),
        pytest.param(
            "PUT", f"{API}/settings", b'{"horizon": true}', ("body", "horizon"), id="horizon-bool"
        ),
        pytest.param(
            "PUT", f"{API}/settings", b'{"robot_prior_strength": false}',
            ("body", "robot_prior_strength"), id="prior-strength-bool"
        ),
        pytest.param(
            "PUT",
            f"{API}/settings",
            f'{{"horizon": {HUGE}}}'.encode(),
            ("body", "horizon"),
            id="horizon-huge",
        ),
        pytest.param(
            "PUT",
            f"{API}/settings/prior-strength",
            b'{"object": "ball", "prior_strength": -1}',
            ("body", "prior_strength"),
            id="prior-strength-negative",
        ),
        pytest.param(
            "PUT",
            f"{API}/settings/prior-strength",
            f'{{"object": "ball", "state": {HUGE}, "goal": 1, "prior_strength": 1}}'.encode(),
            ("body", "state"),
            id="prior-strength-state-huge",
        ),
        pytest.param(
            "PUT",
            f"{API}/transitions/24/{HUGE}",
            b'{"class": "easy"}',
            ("path", "to_grasp"),
            id="transition-to-huge",
        ),
        pytest.param(
            "PUT",
            f"{API}/transitions/-24/27",
            b'{"class": "easy"}',
            ("path", "from_grasp"),
            id="transition-from-negative",
        ),
        pytest.param(
            "PUT",
            f"{API}/transitions/24/27",
            b'{"class": "<script>alert(1)</script>"}',
            ("body", "class"),
            id="transition-class-script",
        ),
        pytest.param(
            "POST",
            f"{API}/tokens",
            json.dumps({"name": "n" * 1000, "role": "admin"}).encode(),
            ("body", "name"),
            id="token-name-long",
        ),
        pytest.param(
            "POST",
            f"{API}/tokens",
            b'{"name": "station-2", "role": "root"}',
            ("body", "role"),
            id="token-role-unknown",
        ),
        pytest.param(
            "DELETE", f"{DEMOS}/{HUGE}", b"", ("path", "demonstration_id"), id="retract-huge-id"
        ),
        pytest.param(
            "DELETE",
            f"{DEMOS}/{BEYOND_INT4}",
            b"",
            ("path", "demonstration_id"),
            id="retract-id-beyond-int4",
        ),
        pytest.param(
            "DELETE",
            f"{API}/tokens/{BEYOND_INT4}",
            b"",
            ("path", "token_id"),
            id="revoke-token-beyond-int4",
        ),
        pytest.param(
            "DELETE",
            f"{API}/queries/claims/ball/24/{BEYOND_INT4}",
            b"",
            ("path", "goal"),
            id="release-claim-beyond-int4",
        ),
    ],
)
def test_other_bad_writes_are_refused_naming_the_field(
    client: TestClient,
    method: str,
    path: str,
    payload: bytes,
    location: tuple[str | int, ...],
) -> None:
    before = _lab(client)
    settings = client.get(f"{API}/settings").json()
    _assert_refused(client.request(method, path, content=payload, headers=JSON), location)
    assert _lab(client) == before and client.get(f"{API}/settings").json() == settings


@pytest.mark.parametrize(
    ("path", "params", "location"),
    [
        pytest.param(
            f"{API}/plan",
            {"start": HUGE, "goal": 29, "object": "pen"},
            ("query", "start"),
            id="plan-start-huge",
        ),
        pytest.param(
            f"{API}/plan",
            {"start": -22, "goal": 29, "object": "pen"},
            ("query", "start"),
            id="plan-start-negative",
        ),
        pytest.param(
            f"{API}/plan",
            {"start": 22.5, "goal": 29, "object": "pen"},
            ("query", "start"),
            id="plan-start-float",
        ),
        pytest.param(
            f"{API}/plan",
            {"start": 22, "goal": 29, "object": "pen", "k": HUGE},
            ("query", "k"),
            id="plan-k-huge",
        ),
        pytest.param(
            f"{API}/plan/samples",
            {"start": 22, "goal": 29, "object": "pen", "n": HUGE},
            ("query", "n"),
            id="samples-n-huge",
        ),
        pytest.param(
            f"{API}/plan/samples",
            {"start": 22, "goal": 29, "object": "pen", "seed": HUGE},
            ("query", "seed"),
            id="samples-seed-huge",
        ),
        pytest.param(
            f"{API}/queries", {"limit": HUGE}, ("query", "limit"), id="queries-limit-huge"
        ),
        pytest.param(
            f"{API}/queries", {"limit": -1}, ("query", "limit"), id="queries-limit-negative"
        ),
        pytest.param(DEMOS, {"offset": HUGE}, ("query", "offset"), id="log-offset-huge"),
        pytest.param(DEMOS, {"offset": 2**63}, ("query", "offset"), id="log-offset-2**63"),
        pytest.param(DEMOS, {"limit": HUGE}, ("query", "limit"), id="log-limit-huge"),
        pytest.param(DEMOS, {"subject": "S\x001"}, ("query", "subject"), id="log-subject-nul"),
        pytest.param(DEMOS, {"object": "\x00"}, ("query", "object"), id="log-object-nul"),
        pytest.param(
            f"{DEMOS}/export.csv", {"subject": "\x00"}, ("query", "subject"), id="csv-subject-nul"
        ),
        pytest.param(
            f"{DEMOS}/{HUGE}", {}, ("path", "demonstration_id"), id="demonstration-huge-id"
        ),
        pytest.param(
            f"{DEMOS}/{BEYOND_INT4}",
            {},
            ("path", "demonstration_id"),
            id="demonstration-id-beyond-int4",
        ),
        pytest.param(
            f"{DEMOS}/-1", {}, ("path", "demonstration_id"), id="demonstration-negative-id"
        ),
        pytest.param(
            f"{API}/policy/export",
            {"format": "xlsx"},
            ("query", "format"),
            id="export-format-unknown",
        ),
    ],
)
def test_bad_query_values_are_refused_naming_the_field(
    client: TestClient, path: str, params: dict[str, Any], location: tuple[str | int, ...]
) -> None:
    _assert_refused(client.get(path, params=params), location)


HOSTILE = {
    "subject": "Robert'); DROP TABLE demonstrations;-- ü 漢字 🙂 \u202e",
    "notes": "<script>alert('notes')</script> & \" ' \\ </textarea> \u2028 end",
    "operator": "<img src=x onerror=alert(1)> OR 1=1 --",
}


def test_hostile_text_is_stored_verbatim_and_returned_only_as_json(client: TestClient) -> None:
    recorded = client.post(DEMOS, json={**VALID, **HOSTILE})
    assert recorded.status_code == 201, recorded.text
    one = client.get(f"{DEMOS}/{recorded.json()['id']}")
    assert one.headers["content-type"] == "application/json"
    assert one.headers["x-content-type-options"] == "nosniff"
    assert {k: one.json()[k] for k in HOSTILE} == HOSTILE
    assert b'\\"' in one.content and b"\\\\" in one.content  # quotes and backslashes escaped
    found = client.get(DEMOS, params={"subject": HOSTILE["subject"]}).json()
    assert [d["id"] for d in found["items"]] == [recorded.json()["id"]]
    assert client.get(DEMOS, params={"subject": "x' OR '1'='1"}).json()["total"] == 0
    exported = client.get(f"{DEMOS}/export.csv")
    assert exported.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(exported.text)))
    assert [{k: r[k] for k in HOSTILE} for r in rows] == [HOSTILE]
    assert client.get(f"{API}/queries/next", params={"object": "ball"}).status_code == 200


def test_unicode_subjects_are_distinct_and_kept_exactly(client: TestClient) -> None:
    composed, decomposed = "José", "Jose\u0301"
    for subject in (composed, decomposed, "S" * 128, "🙂" * 128):
        assert client.post(DEMOS, json={**VALID, "subject": subject}).status_code == 201
    for subject in (composed, decomposed, "S" * 128, "🙂" * 128):
        found = client.get(DEMOS, params={"subject": subject}).json()["items"]
        assert [d["subject"] for d in found] == [subject]


def test_a_transition_reason_with_markup_is_returned_verbatim(client: TestClient) -> None:
    reason = "<b onmouseover=alert(1)>slips</b>'; --"
    response = client.put(f"{API}/transitions/24/27", json={"class": "complex", "reason": reason})
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "application/json"
    assert response.json()["reason"] == reason


def test_every_route_with_a_json_body_refuses_repeated_keys(client: TestClient) -> None:
    routers = [importlib.import_module(f"app.api.routes.{m.name}").router
               for m in pkgutil.iter_modules(app.api.routes.__path__)]
    with_body = [route for router in routers for route in router.routes
                 if isinstance(route, APIRoute) and route.body_field is not None]
    assert len(with_body) == 14  # with the batch, skips, camera and speed routes
    assert [route.path for route in with_body if not isinstance(route, StrictJsonRoute)] == []
    repeated = b'{"object": "ball", "from": 24, "to": 14, "success": true, "success": false}'
    response = client.post("/api/v1/executions", content=repeated, headers=JSON)
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body", "success"]
    assert client.get("/api/v1/executions").json()["total"] == 0
    show = client.post("/api/v1/viewer/sessions/s/show", content=b'{"grasp": 1, "grasp": 2}',
                       headers=JSON)
    assert show.status_code == 422 and show.json()["detail"][0]["loc"] == ["body", "grasp"]


@pytest.mark.parametrize(("field", "limit"), [("subject", MAX_NAME_LENGTH),
                                              ("operator", MAX_NAME_LENGTH),
                                              ("notes", MAX_TEXT_LENGTH)])
def test_the_schema_and_the_service_share_one_limit(
    client: TestClient, database_url: str, field: str, limit: int
) -> None:
    assert client.post(DEMOS, json=dict(VALID, **{field: "x" * limit})).status_code == 201
    before = _lab(client)
    _assert_refused(client.post(DEMOS, json=dict(VALID, **{field: "x" * (limit + 1)})),
                    ("body", field))
    assert _lab(client) == before
    arguments = {"object_id": "ball", "sequence": [24, 14], "subject": "S1",
                 field: "x" * (limit + 1)}
    with pytest.raises(InvalidInput, match=f"longer than {limit}") as refused, \
            session_scope(database_url, write=True) as session:  # what the CLI calls
        demonstrations.record(session=session, cache=lab_cache(database_url),
                              recording=demonstrations.Recording(**arguments))
    assert refused.value.location == ("body", field)
