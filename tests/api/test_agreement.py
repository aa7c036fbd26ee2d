"""GET /agreement: per parent set demonstrated by two or more subjects, how far apart they are."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from tests.api.lab import API, ball_progress, record


def test_agreement_appears_once_two_subjects_demonstrate_a_parent_set_differently(
    client: TestClient,
) -> None:
    # S1 and S2 go 24 -> 14 differently; from 9 to 14 they do the same.
    record(client, [24, 14], "S1", times=5)
    assert client.get(f"{API}/agreement", params={"object": "ball"}).json()["parent_sets"] == []
    disputed = record(client, [24, 13, 14], "S2", times=5)
    record(client, [9, 14], "S1", times=3)
    record(client, [9, 14], "S2", times=3)
    record(client, [7, 14], "S3")  # only one subject here: not compared
    report = client.get(f"{API}/agreement", params={"object": "ball"}).json()
    assert report["object"] == "ball" and report["subjects"] == 3
    by_set = {(p["start"], p["goal"]): p for p in report["parent_sets"]}
    assert set(by_set) == {(24, 14), (9, 14)}
    assert report["parent_sets"][0]["start"] == 24  # most disputed first
    assert by_set[(24, 14)] | {"subjects": 2, "observations": 10} == by_set[(24, 14)]
    assert by_set[(24, 14)]["divergence"] > 0.01
    assert by_set[(9, 14)]["divergence"] == pytest.approx(0.0, abs=1e-12)
    summary = ball_progress(client)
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
    assert ball_progress(client)["demonstrations"] == 12


@pytest.mark.parametrize(("params", "location"), [
    ({}, ["query", "object"]),
    ({"object": "cat"}, ["query", "object"]),
    ({"object": "ball", "limit": 0}, ["query", "limit"]),
])
def test_bad_requests_name_the_field(
    anonymous_client: TestClient, params: dict, location: list
) -> None:
    response = anonymous_client.get(f"{API}/agreement", params=params)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == location
