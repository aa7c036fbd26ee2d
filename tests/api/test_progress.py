"""GET /progress (recordings so far, when to stop, the subjects' agreement) and /progress/*:
the Fig. 8 histograms, the plans learning changed (Fig. 9), demonstrations per subject."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.model.active.stopping import DEFAULT_STOP_THRESHOLD, DEFAULT_STOP_WINDOW
from tests.api.lab import API, ball_progress, record


def test_a_fresh_lab_has_gains_on_offer_and_nothing_to_compare(
    anonymous_client: TestClient,
) -> None:
    every = anonymous_client.get(f"{API}/progress").json()
    objects = [o["id"] for o in anonymous_client.get(f"{API}/objects").json()]
    assert [p["object"] for p in every] == objects
    ball = ball_progress(anonymous_client)
    assert (ball["demonstrations"], ball["subjects"]) == (0, 0)
    stopping = ball["stopping"]
    assert stopping["threshold"] == DEFAULT_STOP_THRESHOLD and stopping["stop"] is False
    assert stopping["batch_size"] == 20 and len(stopping["batch"]) == 20
    assert stopping["best_query"] == stopping["batch"][0]
    assert len({(q["start"], q["goal"]) for q in stopping["batch"]}) == 20
    assert stopping["batch_plan_changes"] >= stopping["best_plan_changes"] >= 0
    assert stopping["most_plan_changes"] > DEFAULT_STOP_THRESHOLD
    assert ball["agreement"] == {"compared_parent_sets": 0, "mean_divergence": 0.0,
                                 "max_divergence": 0.0, "most_disputed": None}
    assert len(ball_progress(anonymous_client, batch=5)["stopping"]["batch"]) == 5


def test_the_earlier_rule_flips_with_the_threshold(
    client: TestClient, database_url: str
) -> None:
    best = ball_progress(client)["stopping"]["most_plan_changes"]
    assert ball_progress(client, threshold=best * 0.99)["stopping"][
        "plan_changes_below_threshold"] is False
    high = ball_progress(client, threshold=best * 1.01)["stopping"]
    assert high["plan_changes_below_threshold"] is True and high["threshold"] == best * 1.01
    assert high["stop"] is False  # the rule that decides: fewer recordings than its window
    # The lab's own threshold (a setting), when a request does not ask for one.
    lab = Settings(database_url=database_url, viewer_port=0, stop_threshold=1.0)
    with TestClient(create_app(lab)) as strict:
        assert ball_progress(strict)["stopping"] | {
            "threshold": 1.0, "plan_changes_below_threshold": True} == \
            ball_progress(strict)["stopping"]


def test_the_advice_stops_once_the_last_recordings_left_the_plans_alone(
    client: TestClient,
) -> None:
    fresh = ball_progress(client)["stopping"]
    assert fresh["changed_plans"] is None and fresh["stop"] is False
    assert fresh["window"] == DEFAULT_STOP_WINDOW and fresh["plans"] == 42
    assert 0 < fresh["plan_agreement"] < 1
    plans = client.get(f"{API}/plan", params={"start": 13, "goal": 14, "object": "ball",
                                              "k": 2}).json()["sequences"]
    other = plans[1]["grasps"]  # the humans take the second plan
    record(client, other, "S1", times=20)
    moved = ball_progress(client, window=20)["stopping"]
    assert moved["changed_plans"] >= 1 and moved["stop"] is False
    assert ball_progress(client, window=20, most_changed=1.0)["stopping"]["stop"] is True
    assert ball_progress(client, window=21)["stopping"]["changed_plans"] is None
    record(client, other, "S2")
    settled = ball_progress(client, window=1)["stopping"]
    assert settled["changed_plans"] == 0 and settled["stop"] is True
    for bad in ({"window": 0}, {"most_changed": 1.5}, {"most_changed": "nan"}):
        response = client.get(f"{API}/progress", params={"object": "ball", **bad})
        assert response.status_code == 422 and next(iter(bad)) in response.text


def test_recording_a_query_lowers_the_plan_changes_it_offers(client: TestClient) -> None:
    by_plans = {"object": "ball", "strategy": "expected-plan-change", "limit": 10000}

    def offered(start: int, goal: int) -> float:
        ranked = client.get(f"{API}/queries", params=by_plans).json()
        return next(q["score"] for q in ranked if (q["start"], q["goal"]) == (start, goal))

    query = client.get(f"{API}/queries", params=by_plans).json()[0]
    before = offered(query["start"], query["goal"])
    assert before > 0
    plan = client.get(f"{API}/plan", params={"start": query["start"], "goal": query["goal"],
                                             "object": "ball"}).json()
    record(client, plan["sequences"][0]["grasps"], "S1", times=10)
    # Ten answers alike put the plan's moves ten counts ahead: one more cannot flip them.
    assert offered(query["start"], query["goal"]) < before


@pytest.mark.parametrize(("url", "params", "location"), [
    ("/progress", {"object": "cat"}, ["query", "object"]),
    ("/progress", {"threshold": -1}, ["query", "threshold"]),
    ("/progress", {"threshold": "nan"}, ["query", "threshold"]),
    ("/progress", {"batch": 0}, ["query", "batch"]),
])
def test_bad_requests_name_the_field(
    anonymous_client: TestClient, url: str, params: dict, location: list
) -> None:
    response = anonymous_client.get(f"{API}{url}", params=params)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == location


def _top_plan(client: TestClient, start: int, goal: int) -> list[int]:
    plan = client.get(f"{API}/plan", params={"start": start, "goal": goal, "object": "ball",
                                             "k": 2}).json()
    return [s["grasps"] for s in plan["sequences"]]


def test_entropy_histograms_before_learning_agree(client: TestClient) -> None:
    report = client.get(f"{API}/progress/entropy", params={"object": "ball", "bins": 5}).json()
    assert report["object"] == "ball" and report["changed"] == 0
    assert report["initial"]["counts"] == report["learned"]["counts"]
    assert sum(report["initial"]["counts"]) == report["parent_sets"] > 0
    assert len(report["initial"]["edges"]) == 6 and sum(report["difference"]["counts"]) == 0
    entropy = client.get(f"{API}/entropy", params={"object": "ball"}).json()
    assert report["parent_sets"] == len(entropy)


def test_learning_moves_the_histograms_and_a_best_plan(client: TestClient) -> None:
    top = client.get(f"{API}/queries/next", params={"object": "ball"}).json()
    start, goal = top["start"], top["goal"]
    best, runner_up = _top_plan(client, start, goal)
    assert client.get(f"{API}/progress/changed-plans", params={"object": "ball"}).json() == []
    for subject in ("S1", "S2", "S3", "S4", "S5") * 4:
        record(client, runner_up, subject)
    report = client.get(f"{API}/progress/entropy", params={"object": "ball"}).json()
    assert report["changed"] >= len(runner_up) - 1
    assert sum(report["difference"]["counts"]) == report["changed"]
    changes = client.get(f"{API}/progress/changed-plans", params={"object": "ball"}).json()
    mine = [c for c in changes if (c["start"], c["goal"]) == (start, goal)]
    assert mine and mine[0]["initial"]["grasps"] == best
    assert mine[0]["learned"]["grasps"] == runner_up == _top_plan(client, start, goal)[0]


def test_subject_counts_keep_retracted_apart(client: TestClient) -> None:
    (first,) = record(client, [24, 14, 27], "S1")
    record(client, [24, 14, 27], "S1")
    record(client, [24, 14, 27], "S2", object_id="pen")
    assert client.delete(f"{API}/demonstrations/{first}").status_code == 200
    counts = client.get(f"{API}/progress/subjects").json()
    assert counts == [{"subject": "S1", "demonstrations": 1, "retracted": 1},
                      {"subject": "S2", "demonstrations": 1, "retracted": 0}]
    pen = client.get(f"{API}/progress/subjects", params={"object": "pen"}).json()
    assert pen == [{"subject": "S2", "demonstrations": 1, "retracted": 0}]


def test_subject_counts_need_a_token(anonymous_client: TestClient) -> None:
    assert anonymous_client.get(f"{API}/progress/subjects").status_code == 401


def test_unknown_objects_are_422(client: TestClient) -> None:
    for path in ("progress/entropy", "progress/changed-plans", "graph"):
        response = client.get(f"{API}/{path}", params={"object": "spoon"})
        assert response.status_code == 422
        assert response.json()["detail"][0]["loc"] == ["query", "object"]
