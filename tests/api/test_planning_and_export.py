"""GET /plan, /plan/samples, /queries, /entropy, /policy/export, /settings, /healthz."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from fastapi.testclient import TestClient

API = "/api/v1"


#: The number each plan order ranks by (after the policy order's generated first sequence).
_RANKED_BY = {"policy": "choice_score", "success": "success_probability",
              "likelihood": "policy_probability"}


@pytest.mark.parametrize("order", [None, *_RANKED_BY])
def test_plan_lists_sequences_in_the_order_it_names(client: TestClient, order) -> None:
    params = {"start": 11, "goal": 27, "object": "ball", "k": 4}
    if order:
        params["order"] = order
    body = client.get(f"{API}/plan", params=params).json()
    assert (body["start"], body["goal"], body["object"], body["policy"], body["order"]) == (
        11, 27, "ball", "learned", order or "policy")
    sequences = body["sequences"]
    ranked = sequences[1:] if body["order"] == "policy" else sequences
    values = [s[_RANKED_BY[body["order"]]] for s in ranked]
    assert len(sequences) == 4
    assert all(a >= b * (1 - 1e-9) for a, b in zip(values, values[1:]))  # ties within float noise
    assert len({tuple(s["grasps"]) for s in sequences}) == 4
    for s in sequences:
        assert s["grasps"][0] == 11 and s["grasps"][-1] == 27 and len(s["grasps"]) <= 6
        assert 0 < s["success_probability"] <= 1 and 0 < s["choice_score"] <= 1


def test_the_policy_order_starts_with_the_policys_own_choices(client: TestClient) -> None:
    """Under the initial policy the generated sequence takes a most probable move at each step
    (choice score 1) and is at least as sure to succeed as the likeliest sequence."""
    params = {"start": 11, "goal": 14, "object": "ball", "policy": "initial"}
    [generated] = client.get(f"{API}/plan", params={**params, "k": 1}).json()["sequences"]
    [likeliest] = client.get(f"{API}/plan", params={**params, "k": 1, "order": "likelihood"}
                             ).json()["sequences"]
    [surest] = client.get(f"{API}/plan", params={**params, "k": 1, "order": "success"}
                          ).json()["sequences"]
    assert generated["choice_score"] == 1.0
    assert generated["success_probability"] == pytest.approx(surest["success_probability"])
    assert generated["success_probability"] >= likeliest["success_probability"]


def test_plan_from_goal_is_the_one_grasp_sequence(client: TestClient) -> None:
    body = client.get(f"{API}/plan", params={"start": 13, "goal": 13, "object": "ball"}).json()
    assert body["sequences"] == [{"grasps": [13], "parts": ["ball"], "policy_probability": 1.0,
                                  "success_probability": 1.0, "choice_score": 1.0}]


def test_plan_with_no_feasible_sequence_is_an_empty_list(client: TestClient) -> None:
    ball = {o["id"]: o for o in client.get(f"{API}/objects").json()}["ball"]
    blocked = ball["infeasible_grasps"][0]
    body = client.get(f"{API}/plan", params={"start": 13, "goal": blocked, "object": "ball"})
    assert body.status_code == 200 and body.json()["sequences"] == []
    assert f"goal grasp {blocked}" in body.json()["reason"]


def test_an_empty_plan_between_parts_names_the_parts(client: TestClient) -> None:
    """With the slides from the mug's body up to its rim overridden impossible, a mug wrapped by
    its body cannot end spanned from the top: the reason names the parts, and that the hand
    would let go (body and top are not adjacent)."""
    mug = {o["id"]: o for o in client.get(f"{API}/objects").json()}["mug_body"]
    parts = {p["name"]: p["grasps"] for p in mug["parts"]}
    for source in parts["body"]:
        for target in parts["rim"]:
            response = client.put(f"{API}/transitions/{source}/{target}", json={
                "class": "impossible", "object": "mug_body", "reason": "test: no slide"})
            assert response.status_code == 200, response.text
    answer = client.get(f"{API}/plan", params={
        "start": parts["body"][0], "goal": parts["top"][0], "object": "mug_body"}).json()
    assert answer["sequences"] == []
    assert "the mug (by the body)'s body" in answer["reason"] and "its top" in answer["reason"]
    assert "without letting go" in answer["reason"]


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"start": 99, "goal": 27, "object": "ball"}, "start"),
        ({"start": 24, "goal": 0, "object": "ball"}, "goal"),
        ({"start": 24, "goal": 27, "object": "spoon"}, "object"),
        ({"start": 24, "goal": 27, "object": "ball", "k": 0}, "k"),
        ({"start": 24, "goal": 27, "object": "ball", "policy": "best"}, "policy"),
        ({"start": 24, "goal": 27, "object": "ball", "order": "shortest"}, "order"),
        ({"start": "x", "goal": 27, "object": "ball"}, "start"),
        ({"goal": 27, "object": "ball"}, "start"),
    ],
)
def test_plan_bad_input_names_the_field(client: TestClient, params, field) -> None:
    response = client.get(f"{API}/plan", params=params)
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["query", field]


def test_samples_are_seeded_chains_from_start(client: TestClient) -> None:
    params = {"start": 11, "goal": 27, "object": "ball", "n": 50, "seed": 3}
    first = client.get(f"{API}/plan/samples", params=params).json()
    assert first == client.get(f"{API}/plan/samples", params=params).json()
    assert len(first["sequences"]) == 50 and first["order"] is None
    assert all(s[0] == 11 and len(s) <= 6 for s in first["sequences"])


def test_samples_sorted_by_an_order_are_the_same_draws(client: TestClient) -> None:
    params = {"start": 11, "goal": 27, "object": "ball", "n": 50, "seed": 3}
    drawn = client.get(f"{API}/plan/samples", params=params).json()["sequences"]
    body = client.get(f"{API}/plan/samples", params={**params, "order": "success"}).json()
    assert body["order"] == "success"
    assert sorted(body["sequences"]) == sorted(drawn)
    p = {(t["from"], t["to"]): t["p"]
         for t in client.get(f"{API}/transitions", params={"object": "ball"}).json()}
    reached = [math.prod(p[a, b] for a, b in zip(s, s[1:])) for s in body["sequences"]
               if s[-1] == 27]
    assert len(set(reached)) > 1 and reached == sorted(reached, reverse=True)
    assert [s[-1] == 27 for s in body["sequences"]] == sorted(
        (s[-1] == 27 for s in body["sequences"]), reverse=True)


def test_queries_are_ranked_by_normalised_entropy(client: TestClient) -> None:
    entropy = {"object": "pen", "strategy": "entropy"}
    ranked = client.get(f"{API}/queries", params={**entropy, "limit": 50}).json()
    assert len(ranked) == 50
    values = [q["normalized_entropy"] for q in ranked]
    assert values == sorted(values, reverse=True)
    assert all(q["object"] == "pen" and q["start"] != q["goal"] for q in ranked)
    assert client.get(f"{API}/queries/next", params=entropy).json() == ranked[0]


def _normalized_entropy(q: list[float]) -> float:
    """H' of eq. 19 written out: -sum q ln q / ln K over the K actions with q > 0."""
    positive = [x for x in q if x > 0]
    return -sum(x * math.log(x) for x in positive) / math.log(len(positive))


def test_entropy_reports_both_policies(client: TestClient) -> None:
    fresh = client.get(f"{API}/entropy", params={"object": "ball"}).json()
    assert fresh and all(r["initial"] == r["learned"] and r["demonstrations"] == 0
                         for r in fresh)
    for _ in range(3):
        assert client.post(f"{API}/demonstrations", json={
            "object": "ball", "sequence": [11, 13, 27], "subject": "S"}).status_code == 201
    rows = {(r["start"], r["goal"]): r
            for r in client.get(f"{API}/entropy", params={"object": "ball"}).json()}
    policy = client.get(f"{API}/policy/export").json()["policy"]
    demonstrated = {(11, 27): 13, (13, 27): 27}  # parent set: the action seen three times
    for (state, goal), action in demonstrated.items():
        cells = [r for r in policy if (r["object"], r["state"], r["goal"]) == ("ball", state, goal)]
        q0 = {r["action"]: r["q_initial"] for r in cells}
        assert {r["action"]: r["count"] for r in cells if r["count"]} == {action: 3}
        learned = [(30 * q + 3 * (a == action)) / (30 + 3) for a, q in q0.items()]  # eq. 17
        row = rows[(state, goal)]
        assert row["demonstrations"] == 3
        assert row["initial"] == pytest.approx(_normalized_entropy(list(q0.values())), abs=1e-12)
        assert row["learned"] == pytest.approx(_normalized_entropy(learned), abs=1e-12)
        assert row["learned"] != pytest.approx(row["initial"], abs=1e-6)
    unchanged = [r for key, r in rows.items() if key not in demonstrated]
    assert unchanged and all(r["learned"] == pytest.approx(r["initial"], abs=1e-12)
                             and r["demonstrations"] == 0 for r in unchanged)


def test_json_export_format(client: TestClient) -> None:
    response = client.get(f"{API}/policy/export", params={"format": "json"})
    document = response.json()
    assert document["format"] == "inhand-policy" and document["version"] == 1
    assert document["horizon"] == 5 and document["prior_strength"] == 30
    assert len(document["grasps"]) == 33 and len(document["objects"]) == 9
    assert all(t["p"] > 0 and t["from"] != t["to"] for t in document["transitions"])
    row = document["policy"][0]
    assert set(row) >= {"object", "state", "goal", "action", "q_initial", "count", "q_learned"}
    assert all(r["state"] != r["goal"] for r in document["policy"])
    assert "attachment" in response.headers["content-disposition"]


def test_csv_export_has_the_policy_rows(client: TestClient) -> None:
    text = client.get(f"{API}/policy/export", params={"format": "csv"}).text
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["object", "state", "goal", "action", "q_initial", "count", "q_learned"]
    document = client.get(f"{API}/policy/export", params={"format": "json"}).json()
    assert len(rows) - 1 == len(document["policy"])


def test_npz_export_has_the_dense_arrays(client: TestClient) -> None:
    client.post(f"{API}/demonstrations", json={"object": "ball", "sequence": [24, 14],
                                                "subject": "S"})
    blob = client.get(f"{API}/policy/export", params={"format": "npz"}).content
    arrays = np.load(io.BytesIO(blob))
    assert arrays["q_initial"].shape == (9, 33, 33, 33)
    assert arrays["success"].shape == (9, 33, 33)
    ball = list(arrays["object_ids"]).index("ball")
    assert arrays["counts"][ball, 23, 13, 13] == 1
    assert arrays["counts"].sum() == 1


def test_export_rejects_unknown_format(client: TestClient) -> None:
    response = client.get(f"{API}/policy/export", params={"format": "xml"})
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["query",
                                                                                   "format"]


def test_settings_change_rebuilds_the_policy(client: TestClient) -> None:
    assert client.get(f"{API}/settings").json() == {"horizon": 5, "p_easy": 0.8,
                                                    "p_complex": 0.2, "p_impossible": 0.0,
                                                    "prior_strength": 30.0,
                                                    "robot_prior_strength": 10.0,
                                                    "query_strategy": "expected-plan-change-ahead"}
    client.post(f"{API}/demonstrations", json={"object": "ball", "sequence": [24, 14],
                                                "subject": "S"})
    response = client.put(f"{API}/settings", json={"prior_strength": 0})
    assert response.status_code == 200 and response.json()["prior_strength"] == 0
    document = client.get(f"{API}/policy/export").json()
    row = next(r for r in document["policy"] if (r["object"], r["state"], r["goal"])
               == ("ball", 24, 14) and r["action"] == 14)
    assert row["q_learned"] == 1.0  # counts alone with h_i = 0
    bad = client.put(f"{API}/settings", json={"p_easy": 1.5})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["body", "p_easy"]


def test_prior_strength_override_for_one_parent_set(client: TestClient) -> None:
    client.post(f"{API}/demonstrations", json={"object": "ball", "sequence": [13, 27],
                                                "subject": "S"})
    response = client.put(f"{API}/settings/prior-strength",
                          json={"object": "ball", "state": 13, "goal": 27, "prior_strength": 0})
    assert response.status_code == 204
    rows = client.get(f"{API}/policy/export").json()["policy"]
    ball = {(r["state"], r["goal"], r["action"]): r for r in rows if r["object"] == "ball"}
    assert ball[(13, 27, 27)]["q_learned"] == 1.0
    assert abs(ball[(13, 14, 27)]["q_learned"] - ball[(13, 14, 27)]["q_initial"]) < 1e-12


def test_healthz(client: TestClient) -> None:
    body = client.get(f"{API}/healthz").json()
    assert body["status"] == "ok" and body["revision"] == 0


def test_openapi_documents_every_route(client: TestClient) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    for path in ["/api/v1/plan", "/api/v1/queries", "/api/v1/demonstrations",
                 "/api/v1/policy/export", "/api/v1/entropy", "/api/v1/healthz"]:
        assert path in paths
    assert json.dumps(paths)  # serialisable
