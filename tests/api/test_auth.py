"""Tokens and roles: 401 without or with a bad token, 403 for the wrong role, audit log."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.config import Settings
from app.db.engine import session_scope
from app.db.tables import ApiTokenRow, DemonstrationRow, WriteLogRow
from app.main import create_app
from app.services.auth import hash_token

API = "/api/v1"
DEMO = {"object": "ball", "sequence": [24, 14], "subject": "S1"}

WRITES = [
    ("post", f"{API}/demonstrations", DEMO, "operator"),
    ("delete", f"{API}/demonstrations/1", None, "operator"),
    ("post", f"{API}/queries/claim", {}, "operator"),
    ("post", f"{API}/queries/skips", {"object": "ball", "start": 24, "goal": 27,
                                      "subject": "S1", "reason": "could_not_do_it"}, "operator"),
    ("put", f"{API}/transitions/24/14", {"class": "easy"}, "admin"),
    ("delete", f"{API}/transitions/24/14?object=ball", None, "admin"),
    ("put", f"{API}/settings", {"prior_strength": 10}, "admin"),
    ("put", f"{API}/settings/prior-strength", {"object": "ball", "prior_strength": 3}, "admin"),
    ("post", f"{API}/tokens", {"name": "x", "role": "operator"}, "admin"),
    ("get", f"{API}/tokens", None, "admin"),
]


def _call(client: TestClient, method: str, url: str, body, token: str | None):
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return client.request(method.upper(), url, json=body, headers=headers)


@pytest.mark.parametrize(("method", "url", "body", "role"), WRITES)
def test_writes_refuse_missing_and_wrong_tokens(anonymous_client, method, url, body, role):
    missing = _call(anonymous_client, method, url, body, None)
    assert missing.status_code == 401
    assert missing.json()["detail"][0]["loc"] == ["header", "authorization"]
    assert _call(anonymous_client, method, url, body, "inh_wrong").status_code == 401


@pytest.mark.parametrize(("method", "url", "body", "role"),
                         [w for w in WRITES if w[3] == "admin"])
def test_admin_writes_refuse_an_operator_token(anonymous_client, operator_token, method, url,
                                               body, role):
    response = _call(anonymous_client, method, url, body, operator_token)
    assert response.status_code == 403
    assert "admin" in response.json()["detail"][0]["msg"]


def test_operator_records_and_the_write_names_its_token(anonymous_client, operator_token,
                                                        database_url):
    response = _call(anonymous_client, "post", f"{API}/demonstrations", DEMO, operator_token)
    assert response.status_code == 201
    with session_scope(database_url) as session:
        token = session.scalar(select(ApiTokenRow).where(
            ApiTokenRow.token_hash == hash_token(operator_token)))
        row = session.get(DemonstrationRow, response.json()["id"])
        assert row.token_id == token.id and row.operator == token.name
        log = session.scalars(select(WriteLogRow)).all()
        assert [(entry.action, entry.token_id) for entry in log] == [
            ("token.create", None), ("demonstration.record", token.id)]


def test_revoked_token_is_refused(client, anonymous_client):
    created = client.post(f"{API}/tokens", json={"name": "station-2", "role": "operator"}).json()
    assert created["token"].startswith("inh_")
    assert _call(anonymous_client, "post", f"{API}/demonstrations", DEMO,
                 created["token"]).status_code == 201
    assert client.delete(f"{API}/tokens/{created['id']}").json()["revoked_at"] is not None
    assert _call(anonymous_client, "post", f"{API}/demonstrations", DEMO,
                 created["token"]).status_code == 401
    listed = client.get(f"{API}/tokens").json()
    assert all("token" not in t and "token_hash" not in t for t in listed)


def test_reads_are_open_by_default_but_the_log_needs_a_token(anonymous_client):
    assert anonymous_client.get(f"{API}/plan", params={"start": 24, "goal": 14,
                                                       "object": "ball"}).status_code == 200
    assert anonymous_client.get(f"{API}/queries").status_code == 200
    assert anonymous_client.get(f"{API}/policy/export").status_code == 200
    assert anonymous_client.get(f"{API}/demonstrations").status_code == 401
    assert anonymous_client.get(f"{API}/demonstrations/1").status_code == 401


def test_read_access_can_be_restricted_to_token_holders(database_url, operator_token):
    settings = Settings(database_url=database_url, viewer_port=0, read_access="token")
    with TestClient(create_app(settings)) as closed:
        assert closed.get(f"{API}/queries").status_code == 401
        assert closed.get(f"{API}/queries", headers={
            "Authorization": f"Bearer {operator_token}"}).status_code == 200
        assert closed.get(f"{API}/healthz").status_code == 200


def test_security_headers_and_no_cors_by_default(anonymous_client):
    response = anonymous_client.get(f"{API}/grasps", headers={"Origin": "http://evil.example"})
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["x-frame-options"] == "SAMEORIGIN"
    assert "access-control-allow-origin" not in response.headers


def test_request_body_limit(client):
    huge = {"object": "ball", "sequence": [24, 14], "subject": "S", "notes": "x" * 2_000_000}
    response = client.post(f"{API}/demonstrations", json=huge)
    assert response.status_code == 413
    assert client.get(f"{API}/demonstrations").json()["total"] == 0
