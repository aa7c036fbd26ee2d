"""Read answers memoised per (revision, query): the same bytes while nothing was written, the
new model's answer at once after a write, never an answer kept for a failed query, and never
one that skips a token check."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services.lab.cache import lab_cache

API = "/api/v1"
PLAN = {"start": 11, "goal": 27, "object": "ball", "k": 3}
READS = [("/plan", PLAN), ("/plan/samples", {**PLAN, "n": 10, "seed": 3}),
         ("/queries/next", {"object": "ball"})]


def _fresh(client: TestClient, database_url: str, path: str, params: dict) -> bytes:
    """The answer computed now, not taken from the memo."""
    lab_cache(database_url).answers.clear()
    response = client.get(f"{API}{path}", params=params)
    assert response.status_code == 200, response.text
    return response.content


def test_a_repeated_read_is_answered_with_the_same_json(
    client: TestClient, anonymous_client: TestClient, database_url: str
) -> None:
    for path, params in READS:
        lab_cache(database_url).answers.clear()
        first = anonymous_client.get(f"{API}{path}", params=params)  # computed by the route
        again = anonymous_client.get(f"{API}{path}", params=params)  # from the memo
        with_token = client.get(f"{API}{path}", params=params)  # the route, token checked
        for response in (first, again, with_token):
            assert response.status_code == 200
            assert response.headers["content-type"] == "application/json"
            assert response.headers["x-content-type-options"] == "nosniff"
            assert response.content == first.content


def test_after_a_write_every_read_answers_from_the_new_model(
    anonymous_client: TestClient, operator_token: str, database_url: str
) -> None:
    """Posts carry a token, reads none (the memo's own path)."""
    client = anonymous_client
    operator = {"Authorization": f"Bearer {operator_token}"}
    before = {path: client.get(f"{API}{path}", params=params).content for path, params in READS}
    alternative = client.get(f"{API}/plan", params=PLAN).json()["sequences"][1]["grasps"]
    for k in range(30):  # enough to make the alternative the best plan
        response = client.post(f"{API}/demonstrations", json={
            "object": "ball", "sequence": alternative, "subject": f"S{k}"}, headers=operator)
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


def test_a_memoised_answer_still_needs_a_good_token(
    anonymous_client: TestClient, database_url: str
) -> None:
    assert anonymous_client.get(f"{API}/plan", params=PLAN).status_code == 200  # now memoised
    refused = anonymous_client.get(f"{API}/plan", params=PLAN,
                                   headers={"Authorization": "Bearer not-a-token"})
    assert refused.status_code == 401


def test_a_lab_whose_reads_need_a_token_answers_none_from_the_memo(
    client: TestClient, database_url: str
) -> None:
    assert client.get(f"{API}/plan", params=PLAN).status_code == 200  # memoised
    closed = Settings(database_url=database_url, viewer_port=0, read_access="token")
    with TestClient(create_app(closed)) as anonymous:
        assert anonymous.get(f"{API}/plan", params=PLAN).status_code == 401
