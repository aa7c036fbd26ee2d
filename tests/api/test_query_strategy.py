"""The query_strategy setting: /queries, /queries/next,
/queries/claim and the Progress advice rank by the same strategy, so they agree."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.model.active.strategies import DEFAULT_QUEUE_STRATEGY, QUEUE_STRATEGIES
from tests.api.lab import API, ball_progress


def _keys(queries: list[dict]) -> list[tuple[int, int]]:
    return [(q["start"], q["goal"]) for q in queries]


@pytest.mark.parametrize("name", QUEUE_STRATEGIES)
def test_the_queue_and_the_progress_advice_agree(client: TestClient, name: str) -> None:
    answer = client.put(f"{API}/settings", json={"query_strategy": name})
    assert answer.status_code == 200 and answer.json()["query_strategy"] == name
    advice = ball_progress(client, batch=3)["stopping"]
    assert advice["strategy"] == name
    top = client.get(f"{API}/queries", params={"object": "ball", "limit": 3}).json()
    best = client.get(f"{API}/queries/next", params={"object": "ball"}).json()
    assert best == top[0] and best["strategy"] == name
    assert _keys([best]) == _keys([advice["best_query"]])
    # Three stations claiming one after the other get the advice's batch: chosen jointly where
    # the strategy can, each counting the ones already leased as recorded.
    claimed = [client.post(f"{API}/queries/claim", json={"object": "ball", "station": s})
               for s in "ABC"]
    assert [c.status_code for c in claimed] == [201] * 3
    assert _keys([c.json()["query"] for c in claimed]) == _keys(advice["batch"])


def test_the_default_is_the_simulations_best_and_other_strategies_can_be_asked(
    client: TestClient,
) -> None:
    assert client.get(f"{API}/settings").json()["query_strategy"] == DEFAULT_QUEUE_STRATEGY
    entropy = client.get(f"{API}/queries", params={"object": "ball", "limit": 5,
                                                  "strategy": "entropy"}).json()
    assert [q["strategy"] for q in entropy] == ["entropy"] * 5
    assert [q["score"] for q in entropy] == [q["normalized_entropy"] for q in entropy]
    plans = client.get(f"{API}/queries", params={"object": "ball", "limit": 5}).json()
    assert all(q["strategy"] == DEFAULT_QUEUE_STRATEGY for q in plans)
    assert [q["score"] for q in plans] == sorted((q["score"] for q in plans), reverse=True)


@pytest.mark.parametrize(("method", "url", "kwargs", "location"), [
    ("put", "/settings", {"json": {"query_strategy": "random"}}, ["body", "query_strategy"]),
    ("get", "/queries", {"params": {"strategy": "greedy"}}, ["query", "strategy"]),
    ("get", "/queries/next", {"params": {"strategy": "random"}}, ["query", "strategy"]),
])
def test_unknown_strategies_are_refused_naming_the_field(
    client: TestClient, method: str, url: str, kwargs: dict, location: list
) -> None:
    before = client.get(f"{API}/settings").json()
    response = getattr(client, method)(f"{API}{url}", **kwargs)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == location
    assert "expected-plan-change" in response.text
    assert client.get(f"{API}/settings").json() == before


@pytest.mark.parametrize("strategy", ["expected-kl", "expected-kl-path"])
def test_a_tiny_prior_strength_still_scores_every_query(client: TestClient,
                                                        strategy: str) -> None:
    """prior_strength 1e-320 makes subnormal pseudo-counts; every score stays a number (it was
    null, against the schema: found by the long schemathesis run)."""
    assert client.put(f"{API}/settings", json={"prior_strength": 1e-320}).status_code == 200
    ranked = client.get(f"{API}/queries", params={"strategy": strategy, "limit": 10000}).json()
    assert ranked and all(isinstance(query["score"], float) for query in ranked)
