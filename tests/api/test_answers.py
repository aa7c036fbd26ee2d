"""Read answers memoised per (revision, query): the same bytes while nothing was written, the
new model's answer at once after a write, and never an answer kept for a failed query."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.services.lab_cache import lab_cache

API = "/api/v1"
PLAN = {"start": 24, "goal": 27, "object": "ball", "k": 3}
READS = [("/plan", PLAN), ("/plan/samples", {**PLAN, "n": 10, "seed": 3}),
         ("/queries/next", {"object": "ball"})]


def _fresh(client: TestClient, database_url: str, path: str, params: dict) -> bytes:
    """The answer computed now, not taken from the memo."""
    lab_cache(database_url).answers.clear()
    response = client.get(f"{API}{path}", params=params)
    assert response.status_code == 200, response.text
    return response.content


def test_a_repeated_read_is_answered_with_the_same_json(client: TestClient) -> None:
    for path, params in READS:
        first = client.get(f"{API}{path}", params=params)
        again = client.get(f"{API}{path}", params=params)
        assert first.status_code == again.status_code == 200
        assert first.headers["content-type"] == "application/json"
        assert again.content == first.content


def test_after_a_write_every_read_answers_from_the_new_model(
    client: TestClient, database_url: str
) -> None:
    before = {path: client.get(f"{API}{path}", params=params).content for path, params in READS}
    alternative = client.get(f"{API}/plan", params=PLAN).json()["sequences"][1]["grasps"]
    for k in range(30):  # enough to make the alternative the best plan
        response = client.post(f"{API}/demonstrations", json={
            "object": "ball", "sequence": alternative, "subject": f"S{k}"})
        assert response.status_code == 201, response.text
        after = {path: client.get(f"{API}{path}", params=params).content
                 for path, params in READS}
        assert after == {path: _fresh(client, database_url, path, params)
                         for path, params in READS}
    assert client.get(f"{API}/plan", params=PLAN).json()["sequences"][0]["grasps"] == alternative
    assert after["/plan"] != before["/plan"]


def test_a_refused_query_is_not_kept(client: TestClient, database_url: str) -> None:
    lab_cache(database_url).answers.clear()
    for _ in range(2):
        response = client.get(f"{API}/plan", params={**PLAN, "object": "no-such-object"})
        assert response.status_code == 422 and "object" in response.text
    assert len(lab_cache(database_url).answers) == 0
