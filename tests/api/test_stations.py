"""Several stations: query claims, Idempotency-Key, and a locked database (503, recovery)."""

from __future__ import annotations

import sqlite3
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime, timedelta

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.api.deps import get_clock
from app.db.engine import session_scope
from app.db.tables import QueryClaimRow
from tests.conftest import POSTGRES_URL

API = "/api/v1"
DEMO = {"object": "ball", "sequence": [24, 14, 27], "subject": "S1"}


def _counts(client: TestClient) -> int:
    rows = client.get(f"{API}/policy/export").json()["policy"]
    return sum(r["count"] for r in rows)


def test_retry_with_the_same_key_returns_the_first_answer_and_stores_once(client) -> None:
    first = client.post(f"{API}/demonstrations", json=DEMO, headers={"Idempotency-Key": "k-1"})
    again = client.post(f"{API}/demonstrations", json=DEMO, headers={"Idempotency-Key": "k-1"})
    assert first.status_code == again.status_code == 201
    assert first.json() == again.json()
    assert again.headers["idempotent-replay"] == "true"
    assert client.get(f"{API}/demonstrations").json()["total"] == 1
    assert _counts(client) == 2


def test_a_key_reused_for_another_request_is_a_409(client) -> None:
    client.post(f"{API}/demonstrations", json=DEMO, headers={"Idempotency-Key": "k-2"})
    other = dict(DEMO, subject="S2")
    response = client.post(f"{API}/demonstrations", json=other, headers={"Idempotency-Key": "k-2"})
    assert response.status_code == 409
    assert response.json()["detail"][0]["loc"] == ["header", "idempotency-key"]
    assert client.get(f"{API}/demonstrations").json()["total"] == 1


def test_a_rejected_request_does_not_burn_its_key(client) -> None:
    bad = client.post(f"{API}/demonstrations", json=dict(DEMO, sequence=[24, 99]),
                      headers={"Idempotency-Key": "k-3"})
    assert bad.status_code == 422
    good = client.post(f"{API}/demonstrations", json=DEMO, headers={"Idempotency-Key": "k-3"})
    assert good.status_code == 201


def test_concurrent_retries_with_one_key_store_once(client) -> None:
    def submit(_: int):
        return client.post(f"{API}/demonstrations", json=DEMO,
                           headers={"Idempotency-Key": "k-concurrent"})

    with ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(submit, range(16)))
    assert {a.status_code for a in answers} == {201}
    assert len({a.json()["id"] for a in answers}) == 1
    assert client.get(f"{API}/demonstrations").json()["total"] == 1


def test_claims_hand_out_distinct_queries_in_rank_order(client) -> None:
    assert client.put(f"{API}/settings", json={"query_strategy": "entropy"}).status_code == 200
    ranked = client.get(f"{API}/queries", params={"object": "ball", "limit": 3}).json()
    first = client.post(f"{API}/queries/claim", json={"object": "ball", "station": "A"}).json()
    second = client.post(f"{API}/queries/claim", json={"object": "ball", "station": "B"}).json()
    assert first["query"] == ranked[0] and second["query"] == ranked[1]
    assert first["station"] == "A"


def test_concurrent_claims_never_share_a_query(client) -> None:
    def claim(k: int):
        return client.post(f"{API}/queries/claim", json={"object": "ball", "station": f"S{k}"})

    with ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(claim, range(24)))
    keys = [(a.json()["query"]["start"], a.json()["query"]["goal"]) for a in answers]
    assert all(a.status_code == 201 for a in answers)
    assert len(set(keys)) == len(keys)


def _claims(database_url: str) -> list[tuple[str, int, int]]:
    with session_scope(database_url) as session:
        return [(c.object_id, c.state, c.goal) for c in session.scalars(select(QueryClaimRow))]


def test_submission_releases_the_claim(client, database_url) -> None:
    claimed = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
    start, goal = claimed["start"], claimed["goal"]
    assert _claims(database_url) == [("ball", start, goal)]
    chain = client.get(f"{API}/plan", params={"start": start, "goal": goal,
                                              "object": "ball"}).json()["sequences"][0]["grasps"]
    recorded = client.post(f"{API}/demonstrations", json={"object": "ball", "sequence": chain,
                                                          "subject": "S"})
    assert recorded.status_code == 201
    assert _claims(database_url) == []
    release = client.delete(f"{API}/queries/claims/ball/{start}/{goal}")
    assert release.status_code == 404  # the route answers, and says the claim is gone
    assert release.json()["detail"] == [{"loc": ["path", "goal"], "type": "NotFound",
                                         "msg": f"no claim on ball {start} -> {goal}"}]


class Clock:
    """A clock the test moves on by hand: leases end without waiting for them."""

    def __init__(self) -> None:
        self.now = datetime.now(UTC)

    def __call__(self) -> datetime:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += timedelta(seconds=seconds)


@pytest.fixture
def clock(client: TestClient) -> Clock:
    clock = Clock()
    client.app.dependency_overrides[get_clock] = lambda: clock
    return clock


def _claim(client: TestClient, **body: object) -> dict:
    answer = client.post(f"{API}/queries/claim", json={"object": "ball", **body})
    assert answer.status_code == 201, answer.text
    return answer.json()


def test_a_lease_holds_its_query_until_it_ends(client: TestClient, clock: Clock) -> None:
    first = _claim(client, lease_seconds=60)
    assert datetime.fromisoformat(first["expires_at"]) == clock.now + timedelta(seconds=60)
    clock.advance(59)
    other = _claim(client)["query"]
    assert other != first["query"]  # still held, a second before its end
    assert client.delete(f"{API}/queries/claims/ball/{other['start']}/{other['goal']}"
                         ).status_code == 204
    clock.advance(1)
    assert _claim(client)["query"] == first["query"]  # ended: handed out again


def test_manual_release(client) -> None:
    q = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
    assert client.delete(f"{API}/queries/claims/ball/{q['start']}/{q['goal']}").status_code == 204
    again = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
    assert again == q


@pytest.mark.skipif(POSTGRES_URL is not None, reason="SQLite file locking")
def test_locked_database_is_a_503_and_recovers(client, database_url, monkeypatch) -> None:
    import app.db.engine as engine_module

    monkeypatch.setattr(engine_module, "SQLITE_BUSY_TIMEOUT_MS", 200)
    engine_module.get_engine(database_url).dispose()  # reconnect with the short busy timeout
    engine_module.get_engine.cache_clear()
    engine_module._session_factory.cache_clear()
    path = database_url.removeprefix("sqlite:///")
    blocker = sqlite3.connect(path, timeout=0)
    blocker.execute("BEGIN EXCLUSIVE")
    try:
        locked = client.post(f"{API}/demonstrations", json=DEMO)
        assert locked.status_code == 503
        assert locked.headers["retry-after"] == "1"
        assert "retry" in locked.json()["detail"][0]["msg"]
    finally:
        blocker.rollback()
        blocker.close()
    assert client.post(f"{API}/demonstrations", json=DEMO).status_code == 201
    assert client.get(f"{API}/demonstrations").json()["total"] == 1
