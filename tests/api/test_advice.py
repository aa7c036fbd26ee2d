"""GET /progress (demonstrations, stopping advice, agreement summary) and GET /agreement."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.model.stopping import DEFAULT_STOP_THRESHOLD

API = "/api/v1"


def _record(client: TestClient, sequence: list[int], subject: str, times: int = 1) -> list[int]:
    ids = []
    for _ in range(times):
        response = client.post(f"{API}/demonstrations",
                               json={"object": "ball", "sequence": sequence, "subject": subject})
        assert response.status_code == 201, response.text
        ids.append(response.json()["id"])
    return ids


def _progress(client: TestClient, **params: object) -> dict:
    response = client.get(f"{API}/progress", params={"object": "ball", **params})
    assert response.status_code == 200, response.text
    (found,) = response.json()
    return found


def test_a_fresh_lab_has_gains_on_offer_and_nothing_to_compare(
    anonymous_client: TestClient,
) -> None:
    every = anonymous_client.get(f"{API}/progress").json()
    objects = [o["id"] for o in anonymous_client.get(f"{API}/objects").json()]
    assert [p["object"] for p in every] == objects
    ball = _progress(anonymous_client)
    assert (ball["demonstrations"], ball["subjects"]) == (0, 0)
    stopping = ball["stopping"]
    assert stopping["threshold"] == DEFAULT_STOP_THRESHOLD and stopping["stop"] is False
    assert stopping["batch_size"] == 20 and len(stopping["batch"]) == 20
    assert stopping["best_query"] == stopping["batch"][0]
    assert len({(q["start"], q["goal"]) for q in stopping["batch"]}) == 20
    assert stopping["batch_gain"] > stopping["best_gain"] > DEFAULT_STOP_THRESHOLD
    assert ball["agreement"] == {"compared_parent_sets": 0, "mean_divergence": 0.0,
                                 "max_divergence": 0.0, "most_disputed": None}
    assert len(_progress(anonymous_client, batch=5)["stopping"]["batch"]) == 5


def test_the_stop_recommendation_flips_with_the_threshold(
    client: TestClient, database_url: str
) -> None:
    best = _progress(client)["stopping"]["best_gain"]
    assert _progress(client, threshold=best * 0.99)["stopping"]["stop"] is False
    high = _progress(client, threshold=best * 1.01)["stopping"]
    assert high["stop"] is True and high["threshold"] == best * 1.01
    # The lab's own threshold (a setting), when a request does not ask for one.
    lab = Settings(database_url=database_url, viewer_port=0, stop_threshold=1.0)
    with TestClient(create_app(lab)) as strict:
        assert _progress(strict)["stopping"] | {"threshold": 1.0, "stop": True} == \
            _progress(strict)["stopping"]


def test_a_strong_prior_leaves_nothing_to_learn(client: TestClient) -> None:
    assert client.put(f"{API}/settings", json={"prior_strength": 1e5}).status_code == 200
    stopping = _progress(client)["stopping"]
    # (K - 1) / (2 (h_i + N_i)^2) nats per parent set: ~1e-10 at h_i = 1e5.
    assert stopping["best_gain"] < DEFAULT_STOP_THRESHOLD and stopping["stop"] is True


def test_recording_a_query_lowers_its_expected_gain(client: TestClient) -> None:
    before = _progress(client)["stopping"]
    query = before["best_query"]
    plan = client.get(f"{API}/plan", params={"start": query["start"], "goal": query["goal"],
                                             "object": "ball"}).json()
    _record(client, plan["sequences"][0]["grasps"], "S1", times=10)
    after = _progress(client)["stopping"]
    assert after["best_gain"] <= before["best_gain"]
    assert after["batch_gain"] < before["batch_gain"]


def test_agreement_appears_once_two_subjects_demonstrate_a_parent_set_differently(
    client: TestClient,
) -> None:
    # S1 and S2 go 24 -> 14 differently; from 9 to 14 they do the same.
    _record(client, [24, 14], "S1", times=5)
    assert client.get(f"{API}/agreement", params={"object": "ball"}).json()["parent_sets"] == []
    disputed = _record(client, [24, 13, 14], "S2", times=5)
    _record(client, [9, 14], "S1", times=3)
    _record(client, [9, 14], "S2", times=3)
    _record(client, [7, 14], "S3")  # only one subject here: not compared
    report = client.get(f"{API}/agreement", params={"object": "ball"}).json()
    assert report["object"] == "ball" and report["subjects"] == 3
    by_set = {(p["start"], p["goal"]): p for p in report["parent_sets"]}
    assert set(by_set) == {(24, 14), (9, 14)}
    assert report["parent_sets"][0]["start"] == 24  # most disputed first
    assert by_set[(24, 14)] | {"subjects": 2, "observations": 10} == by_set[(24, 14)]
    assert by_set[(24, 14)]["divergence"] > 0.01
    assert by_set[(9, 14)]["divergence"] == pytest.approx(0.0, abs=1e-12)
    summary = _progress(client)
    assert (summary["demonstrations"], summary["subjects"]) == (17, 3)
    assert summary["agreement"]["compared_parent_sets"] == 2
    assert summary["agreement"]["most_disputed"] == by_set[(24, 14)]
    assert summary["agreement"]["max_divergence"] == by_set[(24, 14)]["divergence"]
    assert summary["agreement"]["mean_divergence"] == pytest.approx(
        by_set[(24, 14)]["divergence"] / 2)
    # Retracted demonstrations no longer count.
    for demonstration in disputed:
        assert client.delete(f"{API}/demonstrations/{demonstration}").status_code == 200
    after = client.get(f"{API}/agreement", params={"object": "ball", "limit": 5}).json()
    assert [(p["start"], p["goal"]) for p in after["parent_sets"]] == [(9, 14)]
    assert _progress(client)["demonstrations"] == 12


@pytest.mark.parametrize(("url", "params", "location"), [
    ("/progress", {"object": "cat"}, ["query", "object"]),
    ("/progress", {"threshold": -1}, ["query", "threshold"]),
    ("/progress", {"threshold": "nan"}, ["query", "threshold"]),
    ("/progress", {"batch": 0}, ["query", "batch"]),
    ("/agreement", {}, ["query", "object"]),
    ("/agreement", {"object": "cat"}, ["query", "object"]),
    ("/agreement", {"object": "ball", "limit": 0}, ["query", "limit"]),
])
def test_bad_requests_name_the_field(
    anonymous_client: TestClient, url: str, params: dict, location: list
) -> None:
    response = anonymous_client.get(f"{API}{url}", params=params)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == location
