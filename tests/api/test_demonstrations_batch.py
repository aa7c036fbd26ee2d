"""POST /demonstrations/batch: all or none in one transaction, the same counts and model as
one request per recording, the bad recording named by index and field, Idempotency-Key."""

from __future__ import annotations

from datetime import datetime

from fastapi.testclient import TestClient

from app.api.schemas import MAX_BATCH_RECORDINGS
from app.db.engine import get_engine
from app.services.lab.cache import lab_cache

API = "/api/v1"
BATCH = [
    {"object": "ball", "sequence": [24, 14, 27], "subject": "S1"},
    {"object": "ball", "sequence": [24, 14, 27], "subject": "S2", "notes": "again"},
    {"object": "pen", "sequence": [22, 29], "subject": "S1"},
    {"object": "ball", "sequence": [24, 13], "subject": "S3"},
]


def _counts(client: TestClient) -> dict[tuple, int]:
    document = client.get(f"{API}/policy/export", params={"format": "json"}).json()
    return {(r["object"], r["state"], r["goal"], r["action"]): r["count"]
            for r in document["policy"] if r["count"]}


def _revision(client: TestClient) -> int:
    return client.get(f"{API}/healthz").json()["revision"]


def test_a_batch_stores_what_one_request_each_would(client: TestClient) -> None:
    before = _revision(client)
    response = client.post(f"{API}/demonstrations/batch", json={"recordings": BATCH})
    assert response.status_code == 201, response.text
    recorded = response.json()["recorded"]
    assert [(r["start"], r["goal"]) for r in recorded] == [(24, 27), (24, 27), (22, 29), (24, 13)]
    ids = [r["id"] for r in recorded]
    assert ids == sorted(ids) and len(set(ids)) == 4
    assert recorded[0]["updated"] == [{"state": 24, "goal": 27, "action": 14},
                                      {"state": 14, "goal": 27, "action": 27}]
    assert _revision(client) == before + 1  # one revision for the batch
    assert _counts(client) == {("ball", 24, 27, 14): 2, ("ball", 14, 27, 27): 2,
                               ("pen", 22, 29, 29): 1, ("ball", 24, 13, 13): 1}
    stored = client.get(f"{API}/demonstrations/{ids[1]}").json()
    assert (stored["subject"], stored["notes"], stored["sequence"]) == ("S2", "again", [24, 14, 27])


def test_the_model_after_a_batch_is_the_one_rebuilt_from_the_database(
    client: TestClient, database_url: str
) -> None:
    client.get(f"{API}/plan", params={"start": 24, "goal": 27, "object": "ball"})  # cached
    assert client.post(f"{API}/demonstrations/batch",
                       json={"recordings": BATCH * 10}).status_code == 201
    queries = [{"start": 24, "goal": 27, "object": "ball", "k": 5},
               {"start": 22, "goal": 29, "object": "pen", "k": 5},
               {"start": 24, "goal": 13, "object": "ball", "k": 5}]
    advanced = [client.get(f"{API}/plan", params=q).json() for q in queries]
    lab_cache(database_url).clear()  # rebuilt from the stored counts
    assert [client.get(f"{API}/plan", params=q).json() for q in queries] == advanced


def test_a_bad_recording_is_named_by_index_and_nothing_is_stored(client: TestClient) -> None:
    before_counts, before_revision = _counts(client), _revision(client)
    bad = [*BATCH[:2], {"object": "ball", "sequence": [24, 99], "subject": "S1"}, BATCH[3]]
    response = client.post(f"{API}/demonstrations/batch", json={"recordings": bad})
    assert response.status_code == 422
    detail = response.json()["detail"][0]
    assert detail["loc"] == ["body", "recordings", 2, "sequence", 1]
    assert "recordings[2]" in detail["msg"] and "99" in detail["msg"]
    unknown = [BATCH[0], {"object": "teapot", "sequence": [24, 14], "subject": "S1"}]
    detail = client.post(f"{API}/demonstrations/batch",
                         json={"recordings": unknown}).json()["detail"][0]
    assert detail["loc"] == ["body", "recordings", 1, "object"]
    blank = [BATCH[0], BATCH[1], BATCH[2], {**BATCH[3], "subject": "  "}]
    detail = client.post(f"{API}/demonstrations/batch",
                         json={"recordings": blank}).json()["detail"][0]
    assert detail["loc"] == ["body", "recordings", 3, "subject"]
    assert _counts(client) == before_counts and _revision(client) == before_revision
    assert client.get(f"{API}/demonstrations").json()["total"] == 0


def test_a_batch_holds_one_to_the_maximum_of_recordings(client: TestClient) -> None:
    for recordings in ([], [BATCH[0]] * (MAX_BATCH_RECORDINGS + 1)):
        response = client.post(f"{API}/demonstrations/batch", json={"recordings": recordings})
        assert response.status_code == 422
        assert response.json()["detail"][0]["loc"][:2] == ["body", "recordings"]
    full = client.post(f"{API}/demonstrations/batch",
                       json={"recordings": [BATCH[0]] * MAX_BATCH_RECORDINGS})
    assert full.status_code == 201 and len(full.json()["recorded"]) == MAX_BATCH_RECORDINGS
    assert _counts(client)[("ball", 24, 27, 14)] == MAX_BATCH_RECORDINGS


def test_a_retried_batch_with_its_key_is_stored_once(client: TestClient) -> None:
    headers = {"Idempotency-Key": "batch-7"}
    first = client.post(f"{API}/demonstrations/batch", json={"recordings": BATCH},
                        headers=headers)
    again = client.post(f"{API}/demonstrations/batch", json={"recordings": BATCH},
                        headers=headers)
    assert first.status_code == again.status_code == 201
    assert again.json() == first.json() and again.headers["Idempotent-Replay"] == "true"
    assert client.get(f"{API}/demonstrations").json()["total"] == len(BATCH)
    other = client.post(f"{API}/demonstrations/batch", json={"recordings": BATCH[:1]},
                        headers=headers)
    assert other.status_code == 409 and client.get(
        f"{API}/demonstrations").json()["total"] == len(BATCH)


def test_a_batch_needs_an_operator_token(anonymous_client: TestClient) -> None:
    response = anonymous_client.post(f"{API}/demonstrations/batch", json={"recordings": BATCH})
    assert response.status_code == 401


def _stored_rows(database_url: str) -> list[tuple]:
    """Every row a demonstration writes, as the database holds it (ids aside; the time as
    its stored type and, on SQLite, the shape of its text)."""
    with get_engine(database_url).connect() as connection:
        def rows(sql: str) -> list[tuple]:
            return [tuple(type(v).__name__ if isinstance(v, datetime) else v for v in row)
                    for row in connection.exec_driver_sql(sql)]
        shape = "length(created_at)" if connection.dialect.name == "sqlite" else "created_at"
        return [*rows("SELECT object_id, sequence, start, goal, subject, operator, notes, "
                      f"token_id IS NOT NULL, stream_id, {shape} FROM demonstrations"),
                *rows("SELECT object_id, state, goal, action, count FROM counts WHERE count > 0"),
                *rows(f"SELECT token_id IS NOT NULL, action, target, {shape} FROM write_log "
                      "WHERE action = 'demonstration.record'"),
                *rows("SELECT object_id, state, goal FROM query_claims")]


def test_one_request_stores_the_same_rows_as_a_batch_of_one(
    client: TestClient, database_url: str
) -> None:
    """One request and a batch of one recording of a claimed query leave the same rows and
    release the claim (both write on the driver, `db.demonstration_write`)."""
    stored = []
    for batch in (False, True):
        before = _revision(client)
        query = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
        recording = {"object": "ball", "sequence": [query["start"], query["goal"]],
                     "subject": "S1", "notes": "n", "stream_id": "glove-1"}
        response = (client.post(f"{API}/demonstrations/batch", json={"recordings": [recording]})
                    if batch else client.post(f"{API}/demonstrations", json=recording))
        assert response.status_code == 201, response.text
        assert _revision(client) == before + 1
        stored.append(_stored_rows(database_url))
        with get_engine(database_url).begin() as connection:  # the next one starts as this did
            for table in ("demonstrations", "counts", "write_log"):
                connection.exec_driver_sql(f"DELETE FROM {table}")
        lab_cache(database_url).clear()
    assert stored[0] == stored[1] and stored[0]
