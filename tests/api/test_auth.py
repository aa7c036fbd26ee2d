"""Tokens and roles: 401 without or with a bad token, 403 for the wrong role, audit log."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.api.contract import api_routes, dependency_calls
from app.api.deps import (
    get_operator_write,
    get_write_session,
    require_admin,
    require_executor,
    require_operator,
)
from app.config import Settings
from app.db.engine import _writer_lock, session_scope
from app.db.tables import ApiTokenRow, DemonstrationRow, WriteLogRow
from app.main import create_app
from app.services.auth import hash_token
from tests.conftest import make_token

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


#: The dependencies that open a write session (the transaction's begins when the route runs
#: it, after every dependency: listed after the role check all the same).
_WRITE_OPENERS = {get_write_session, get_operator_write}

#: Concrete values of the write routes' path parameters.
_PATH_VALUES = {"demonstration_id": "1", "token_id": "1", "from_grasp": "24", "to_grasp": "14",
                "object_id": "ball", "start": "24", "goal": "14", "subject": "S1"}


def _write_routes(app) -> list[tuple[str, str]]:
    """(method, url) of every operation that opens a write session."""
    routes = []
    for route in api_routes(app):
        if _WRITE_OPENERS & set(dependency_calls(route.dependant)):
            url = route.path_format.format(**_PATH_VALUES)
            routes += [(method, url) for method in route.methods]
    return routes


def test_every_write_route_authorises_before_it_opens_its_session(settings):
    """In the order FastAPI resolves them, the role check comes before the write session (and
    with it the writer lock and SQLite's BEGIN IMMEDIATE)."""
    app = create_app(settings)
    checked = 0
    for route in api_routes(app):
        calls = list(dependency_calls(route.dependant))
        opener = next((call for call in calls if call in _WRITE_OPENERS), None)
        if opener is not None:
            roles = [calls.index(check) for check in (require_operator, require_executor,
                                                      require_admin) if check in calls]
            # get_operator_write checks the token and role itself, before its lock and BEGIN
            # (the flood below shows that a bad token never queues for the lock).
            assert opener is get_operator_write or (roles and max(roles) < calls.index(opener)), \
                route.path_format
            checked += 1
    assert checked >= 12


def test_a_flood_of_anonymous_writes_never_queues_for_the_writer_lock(settings, operator_token,
                                                                      database_url):
    """While another writer holds the lock, 200 anonymous writes (to every write route),
    wrong-role writes and valid recordings with a wrong token or a robot's are all answered;
    the operator's own write waits for the lock, and is recorded once the lock is free: the
    flood finished before it, none of it ahead of it."""
    robot_token = make_token(database_url, "robot")
    recordings = [(f"{API}/demonstrations", DEMO),
                  (f"{API}/demonstrations/batch", {"recordings": [DEMO]})]
    app = create_app(settings)
    with TestClient(app) as client, ThreadPoolExecutor(max_workers=16) as pool:
        routes = _write_routes(app)
        with _writer_lock(database_url):
            honest = pool.submit(_call, client, "post", f"{API}/demonstrations", DEMO,
                                 operator_token)
            flood = [pool.submit(_call, client, *routes[k % len(routes)], {}, None)
                     for k in range(200)]
            wrong_role = [pool.submit(_call, client, method, url, {}, operator_token)
                          for method, url in routes if "/tokens" in url or "/settings" in url]
            bad_tokens = {token: [pool.submit(_call, client, "post", url, body, token)
                                  for url, body in recordings * 5]
                          for token in ("inh_wrong", robot_token)}
            flood_statuses = {future.result(timeout=60).status_code for future in flood}
            wrong_statuses = {future.result(timeout=60).status_code for future in wrong_role}
            bad_token_statuses = {token: {future.result(timeout=60).status_code
                                          for future in futures}
                                  for token, futures in bad_tokens.items()}
            assert not honest.done()  # it queues for the lock, as it should
        assert honest.result(timeout=60).status_code == 201
    assert flood_statuses == {401} and wrong_statuses == {403}
    assert bad_token_statuses == {"inh_wrong": {401}, robot_token: {403}}


def _token_id(client: TestClient, name: str) -> int:
    return next(t["id"] for t in client.get(f"{API}/tokens").json() if t["name"] == name)


def test_the_token_in_use_is_revoked_only_when_asked_explicitly(client, anonymous_client):
    other = client.post(f"{API}/tokens", json={"name": "admin-2", "role": "admin"}).json()
    own = _token_id(client, "test-admin")
    refused = client.delete(f"{API}/tokens/{own}")
    assert refused.status_code == 409
    assert refused.json()["detail"][0]["loc"] == ["query", "own_token"]
    assert client.get(f"{API}/tokens").status_code == 200  # still signed in
    revoked = client.delete(f"{API}/tokens/{own}", params={"own_token": "true"})
    assert revoked.status_code == 200 and revoked.json()["revoked_at"] is not None
    assert client.get(f"{API}/tokens").status_code == 401
    assert _call(anonymous_client, "get", f"{API}/tokens", None,
                 other["token"]).status_code == 200


def test_the_last_admin_token_cannot_be_revoked(client, anonymous_client, database_url):
    other = client.post(f"{API}/tokens", json={"name": "admin-2", "role": "admin"}).json()
    own = _token_id(client, "test-admin")
    assert client.delete(f"{API}/tokens/{other['id']}").status_code == 200
    last = client.delete(f"{API}/tokens/{own}", params={"own_token": "true"})
    assert last.status_code == 409 and "last admin token" in last.json()["detail"][0]["msg"]
    operator = client.post(f"{API}/tokens", json={"name": "op", "role": "operator"}).json()
    assert client.delete(f"{API}/tokens/{operator['id']}").status_code == 200
    with session_scope(database_url) as session:
        live = session.scalars(select(ApiTokenRow).where(ApiTokenRow.revoked_at.is_(None)))
        assert [row.name for row in live] == ["test-admin"]
