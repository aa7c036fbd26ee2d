"""POST/GET /executions, GET /robot/estimates and policy=robot in plan, queries and export: a
simulated robot whose true success rates differ from the expert's."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.db.engine import session_scope
from app.db.tables import WriteLogRow
from app.services.lab.cache import LabCache, lab_cache
from tests.conftest import make_token

API = "/api/v1"
#: What this robot really achieves on the ball, against the expert's 0.8 (easy) and 0 (grasp 4
#: is ruled out for the ball): precision sphere to tripod never works, a detour through the
#: quadpod (27) does.
TRUE_P = {(13, 14): 0.0, (13, 27): 0.9, (27, 14): 0.95, (13, 4): 0.7}
EXPERT_P = {(13, 14): 0.8, (13, 27): 0.8, (27, 14): 0.8, (13, 4): 0.0}


def _execute(client: TestClient, start: int, end: int, success: bool, obj: str = "ball"):
    return client.post(f"{API}/executions",
                       json={"object": obj, "from": start, "to": end, "success": success})


def _run_robot(client: TestClient, trials: int, rng: np.random.Generator) -> None:
    """`trials` attempts at each transition of TRUE_P, each succeeding with its true rate."""
    for (start, end), p in TRUE_P.items():
        for _ in range(trials):
            response = _execute(client, start, end, bool(rng.random() < p))
            assert response.status_code == 201, response.text


def _robot_transitions(client: TestClient) -> dict[tuple[int, int], dict]:
    document = client.get(f"{API}/policy/export", params={"policy": "robot"}).json()
    assert document["selected_policy"] == "robot"
    return {(t["from"], t["to"]): t for t in document["transitions"] if t["object"] == "ball"}


def _best(client: TestClient, policy: str, start: int = 13, goal: int = 14) -> dict:
    plan = client.get(f"{API}/plan", params={"start": start, "goal": goal, "object": "ball",
                                             "policy": policy}).json()
    assert plan["policy"] == policy
    return plan["sequences"][0]


def test_learned_p_converges_to_the_robots_rates_and_the_robot_plans_around(
    client: TestClient,
) -> None:
    before = _robot_transitions(client)
    assert before[(13, 14)]["p"] == before[(13, 14)]["p_expert"] == 0.8
    assert (13, 4) not in before  # ruled out by the expert, so not a transition yet
    assert _best(client, "robot")["grasps"] == _best(client, "learned")["grasps"] == [13, 14]
    rng = np.random.default_rng(7)
    errors, done = [], 0
    for total in (5, 40, 200):  # attempts per transition so far
        _run_robot(client, total - done, rng)
        done = total
        learned = _robot_transitions(client)
        errors.append(max(abs(learned[key]["p"] - p) for key, p in TRUE_P.items()))
    # Beta(10 p_expert + S, 10 (1 - p_expert) + F): the prior's pull falls like 10 / (10 + n)
    # (measured: 0.567, 0.180, 0.038).
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.06, errors  # 13 -> 14: the prior's 8 / 210 = 0.038 is left
    for key, row in learned.items():
        if key in TRUE_P:
            assert row["successes"] + row["failures"] == 200
            assert row["p_expert"] == EXPERT_P[key]
            assert row["p"] == pytest.approx((10 * EXPERT_P[key] + row["successes"]) / 210)
        else:
            assert row["successes"] == row["failures"] == 0 and row["p"] == row["p_expert"]
    # The expert's plan is unchanged; the robot's goes around the move it fails at (the most
    # probable chain under q, II-D: the direct move had the largest q before).
    assert _best(client, "learned")["grasps"] == [13, 14]
    robot_best = _best(client, "robot")
    assert robot_best["grasps"] == [13, 27, 14]
    assert robot_best["success_probability"] == pytest.approx(
        learned[(13, 27)]["p"] * learned[(27, 14)]["p"])
    assert robot_best["success_probability"] == pytest.approx(0.9 * 0.95, abs=0.05)
    # ... and where the robot found a way the expert ruled out, it can plan through it.
    assert learned[(13, 4)]["p"] == pytest.approx(0.7, abs=0.06)
    assert _best(client, "robot", 13, 4)["grasps"] == [13, 4]
    expert = client.get(f"{API}/plan", params={"start": 13, "goal": 4, "object": "ball"}).json()
    assert expert["sequences"] == [] and "impossible for the ball" in expert["reason"]


def test_robot_export_rows_queries_and_samples(client: TestClient) -> None:
    for _ in range(30):
        assert _execute(client, 13, 14, False).status_code == 201
    document = client.get(f"{API}/policy/export", params={"policy": "robot"}).json()
    assert document["robot_prior_strength"] == 10.0
    rows = [r for r in document["policy"] if (r["object"], r["state"], r["goal"])
            == ("ball", 13, 14)]
    assert all(r["q"] == r["q_robot"] for r in rows)
    direct = next(r for r in rows if r["action"] == 14)
    assert direct["q_robot"] < direct["q_initial"]  # the robot's direct move is worth less
    learned = client.get(f"{API}/policy/export").json()
    assert "q_robot" not in learned["policy"][0]
    ranked = client.get(f"{API}/queries", params={"object": "ball", "policy": "robot",
                                                  "limit": 5000}).json()
    initial = client.get(f"{API}/queries", params={"object": "ball", "policy": "initial",
                                                   "limit": 5000}).json()
    entropy = {p: {(q["start"], q["goal"]): q["normalized_entropy"] for q in found}
               for p, found in (("robot", ranked), ("initial", initial))}
    assert entropy["robot"][(13, 14)] != entropy["initial"][(13, 14)]
    top = client.get(f"{API}/queries/next", params={"object": "ball", "policy": "robot"})
    assert top.status_code == 200 and top.json() == ranked[0]
    samples = client.get(f"{API}/plan/samples", params={"start": 13, "goal": 14,
                                                        "object": "ball", "policy": "robot"})
    assert samples.status_code == 200 and samples.json()["policy"] == "robot"
    assert all(s[0] == 13 for s in samples.json()["sequences"])
    bad = client.get(f"{API}/plan", params={"start": 24, "goal": 14, "object": "ball",
                                            "policy": "robots"})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "policy"]


def test_estimates_and_the_prior_strength_setting(client: TestClient) -> None:
    for success in (True, False, False, False):
        _execute(client, 13, 14, success)
    _execute(client, 7, 8, True, obj="pen")
    estimate = client.get(f"{API}/robot/estimates", params={"object": "ball"}).json()
    assert estimate == [{"object": "ball", "from": 13, "to": 14, "successes": 1, "failures": 3,
                         "p_expert": 0.8, "alpha": 9.0, "beta": pytest.approx(5.0),
                         "p": pytest.approx(9 / 14), "sd": pytest.approx(
                             np.sqrt(9 / 14 * 5 / 14 / 15))}]
    assert len(client.get(f"{API}/robot/estimates").json()) == 2
    # With no imaginary trials the robot's p is its own success rate.
    response = client.put(f"{API}/settings", json={"robot_prior_strength": 0})
    assert response.status_code == 200 and response.json()["robot_prior_strength"] == 0
    assert _robot_transitions(client)[(13, 14)]["p"] == 0.25
    bad = client.put(f"{API}/settings", json={"robot_prior_strength": -1})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == [
        "body", "robot_prior_strength"]


def test_executions_are_listed_newest_first_and_logged(
    anonymous_client: TestClient, database_url: str
) -> None:
    robot_token = make_token(database_url, "robot", "arm-1")
    headers = {"Authorization": f"Bearer {robot_token}"}
    for start, end, success in ((24, 14, True), (9, 14, False)):
        response = anonymous_client.post(
            f"{API}/executions", headers=headers,
            json={"object": "ball", "from": start, "to": end, "success": success,
                  "notes": "gripper v2"})
        assert response.status_code == 201
    assert response.json()["from"] == 9 and response.json()["notes"] == "gripper v2"
    page = anonymous_client.get(f"{API}/executions", params={"object": "ball"},
                                headers=headers).json()
    assert page["total"] == 2 and [e["from"] for e in page["items"]] == [9, 24]
    assert page["items"][0]["created_at"].endswith("Z")
    assert anonymous_client.get(f"{API}/executions", params={"object": "pen"},
                                headers=headers).json()["total"] == 0
    with session_scope(database_url) as session:
        log = session.scalars(select(WriteLogRow)).all()
        assert [(e.action, e.target) for e in log] == [
            ("token.create", "1 robot arm-1"), ("execution.record", "ball 24-14 success"),
            ("execution.record", "ball 9-14 failure")]


def test_who_may_record_and_read_executions(
    anonymous_client: TestClient, database_url: str, operator_token: str
) -> None:
    body = {"object": "ball", "from": 24, "to": 14, "success": True}
    missing = anonymous_client.post(f"{API}/executions", json=body)
    assert missing.status_code == 401
    assert missing.json()["detail"][0]["loc"] == ["header", "authorization"]
    wrong = anonymous_client.post(f"{API}/executions", json=body,
                                  headers={"Authorization": "Bearer inh_wrong"})
    assert wrong.status_code == 401
    assert anonymous_client.get(f"{API}/executions").status_code == 401
    robot = {"Authorization": f"Bearer {make_token(database_url, 'robot')}"}
    operator = {"Authorization": f"Bearer {operator_token}"}
    for headers in (robot, operator):
        assert anonymous_client.post(f"{API}/executions", json=body,
                                     headers=headers).status_code == 201
    # A robot's token records executions only.
    demonstration = anonymous_client.post(
        f"{API}/demonstrations", json={"object": "ball", "sequence": [24, 14], "subject": "S"},
        headers=robot)
    assert demonstration.status_code == 403
    assert "operator" in demonstration.json()["detail"][0]["msg"]
    assert anonymous_client.put(f"{API}/settings", json={"robot_prior_strength": 1},
                                headers=robot).status_code == 403
    assert anonymous_client.get(f"{API}/executions", headers=robot).json()["total"] == 2


@pytest.mark.parametrize(("body", "location"), [
    ({"object": "cat", "from": 24, "to": 14, "success": True}, ["body", "object"]),
    ({"object": "ball", "from": 99, "to": 14, "success": True}, ["body", "from"]),
    ({"object": "ball", "from": 24, "to": 0, "success": True}, ["body", "to"]),
    ({"object": "ball", "from": 24, "to": 24, "success": True}, ["body", "to"]),
    ({"object": "ball", "from": 24, "to": 14, "success": "yes"}, ["body", "success"]),
    ({"object": "ball", "from": "24", "to": 14, "success": True}, ["body", "from"]),
    ({"object": "ball", "from": 24, "to": 14}, ["body", "success"]),
    ({"object": "ball", "from_grasp": 24, "from": 24, "to": 14, "success": True},
     ["body", "from_grasp"]),
    ({"object": "ball", "from": 24, "to": 14, "success": True, "notes": "a\x00b"},
     ["body", "notes"]),
])
def test_bad_executions_are_refused_naming_the_field(
    client: TestClient, database_url: str, body: dict, location: list
) -> None:
    response = client.post(f"{API}/executions", json=body)
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == location
    assert client.get(f"{API}/executions").json()["total"] == 0


def test_the_robot_model_is_built_once_per_revision(client: TestClient, database_url: str) -> None:
    cache = lab_cache(database_url)
    assert _execute(client, 24, 14, False).status_code == 201
    snapshot = cache.current()
    model = snapshot.robot_model()
    assert cache.current().robot_model() is model  # cached, not rebuilt per request
    client.post(f"{API}/demonstrations", json={"object": "ball", "sequence": [24, 14],
                                                "subject": "S"})
    advanced = cache.current()
    assert advanced.revision == snapshot.revision + 1
    assert advanced.robot_model() is model  # demonstrations do not change the robot's p
    assert _execute(client, 24, 14, True).status_code == 201
    after = cache.current()
    assert after.robot_model() is not model
    # The advanced cache equals what another process reads from the database.
    fresh = LabCache(database_url).current()
    assert fresh.revision == after.revision
    np.testing.assert_array_equal(fresh.robot.successes, after.robot.successes)
    np.testing.assert_array_equal(fresh.robot.failures, after.robot.failures)
    np.testing.assert_allclose(fresh.robot_model().success, after.robot_model().success)
