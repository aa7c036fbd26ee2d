"""POST/GET/DELETE /demonstrations: counts, posterior (eq. 17), novelty, bad input."""

from __future__ import annotations

import math

import pytest
from fastapi.testclient import TestClient

API = "/api/v1"


def _plan(client: TestClient, start: int, goal: int, obj: str = "ball", policy: str = "learned"):
    response = client.get(f"{API}/plan", params={"start": start, "goal": goal, "object": obj,
                                                 "k": 3, "policy": policy})
    assert response.status_code == 200, response.text
    return response.json()


def _q_rows(client: TestClient, fmt: str = "json") -> dict[tuple, dict]:
    document = client.get(f"{API}/policy/export", params={"format": fmt}).json()
    return {(r["object"], r["state"], r["goal"], r["action"]): r for r in document["policy"]}


def _post(client: TestClient, sequence, obj="ball", subject="S1", **extra):
    return client.post(f"{API}/demonstrations",
                       json={"object": obj, "sequence": sequence, "subject": subject, **extra})


def test_recording_updates_every_parent_set_of_the_chain(client: TestClient) -> None:
    response = _post(client, [24, 14, 27])
    assert response.status_code == 201, response.text
    body = response.json()
    assert body["start"] == 24 and body["goal"] == 27
    assert body["updated"] == [{"state": 24, "goal": 27, "action": 14},
                               {"state": 14, "goal": 27, "action": 27}]
    rows = _q_rows(client)
    assert rows[("ball", 24, 27, 14)]["count"] == 1
    assert rows[("ball", 14, 27, 27)]["count"] == 1


def test_learned_policy_is_the_dirichlet_posterior_eq17(client: TestClient) -> None:
    before = _q_rows(client)
    for subject in ["S1", "S2", "S3"]:  # 11 -> 13 -> 14: two easy moves on the ball
        assert _post(client, [11, 13, 14], subject=subject).status_code == 201
    after = _q_rows(client)
    parent = [(k, r) for k, r in before.items() if k[:3] == ("ball", 11, 14)]
    assert any(key[3] == 13 for key, _ in parent)
    for key, row in parent:
        observed = 3 if key[3] == 13 else 0
        expected = (30 * row["q_initial"] + observed) / (30 + 3)
        assert math.isclose(after[key]["q_learned"], expected, rel_tol=1e-9)
        assert after[key]["count"] == observed
    assert math.isclose(sum(after[k]["q_learned"] for k, _ in parent), 1.0)


def test_queries_and_plans_change_after_demonstrations(client: TestClient) -> None:
    top = client.get(f"{API}/queries/next", params={"object": "ball"}).json()
    start, goal = top["start"], top["goal"]
    before = _plan(client, start, goal)["sequences"][0]["grasps"]
    alternative = _plan(client, start, goal)["sequences"][1]["grasps"]
    for k in range(40):
        assert _post(client, alternative, subject=f"S{k}").status_code == 201
    after = _plan(client, start, goal)["sequences"][0]["grasps"]
    assert after == alternative and after != before
    assert _plan(client, start, goal, policy="initial")["sequences"][0]["grasps"] == before
    ranked = client.get(f"{API}/queries", params={"object": "ball", "limit": 5000}).json()
    entry = next(q for q in ranked if (q["start"], q["goal"]) == (start, goal))
    assert entry["demonstrations"] == 40
    assert entry["normalized_entropy"] < top["normalized_entropy"]


def test_transition_the_expert_called_impossible_is_accepted_as_novel(client: TestClient) -> None:
    ball = {o["id"]: o for o in client.get(f"{API}/objects").json()}["ball"]
    infeasible = ball["infeasible_grasps"][0]
    response = _post(client, [24, infeasible])
    assert response.status_code == 201
    assert response.json()["novel"] == [{"state": 24, "goal": infeasible, "action": infeasible}]


def test_retraction_subtracts_exactly_what_was_added(client: TestClient) -> None:
    initial = _q_rows(client)
    first = _post(client, [24, 14, 27]).json()["id"]
    _post(client, [24, 14, 27], subject="S2")
    response = client.delete(f"{API}/demonstrations/{first}")
    assert response.status_code == 200
    assert response.json()["retracted_at"] is not None
    rows = _q_rows(client)
    assert rows[("ball", 24, 27, 14)]["count"] == 1
    again = client.delete(f"{API}/demonstrations/{first}")
    assert again.status_code == 409
    second = client.get(f"{API}/demonstrations").json()["items"][0]["id"]
    client.delete(f"{API}/demonstrations/{second}")
    final = _q_rows(client)
    for key, row in initial.items():
        assert math.isclose(final[key]["q_learned"], row["q_learned"], abs_tol=1e-12)
    assert client.get(f"{API}/demonstrations/{first}").json()["retracted_at"] is not None


def test_listing_filters_and_pages(client: TestClient) -> None:
    for k in range(5):
        _post(client, [24, 14], subject="A" if k % 2 else "B")
    _post(client, [24, 14], obj="pen", subject="A")
    page = client.get(f"{API}/demonstrations", params={"subject": "A", "limit": 2}).json()
    assert page["total"] == 3 and len(page["items"]) == 2
    assert [d["id"] for d in page["items"]] == sorted((d["id"] for d in page["items"]),
                                                     reverse=True)
    pens = client.get(f"{API}/demonstrations", params={"object": "pen"}).json()
    assert pens["total"] == 1 and pens["items"][0]["sequence"] == [24, 14]


def test_holds_collapse(client: TestClient) -> None:
    body = _post(client, [24, 24, 14, 14, 27]).json()
    assert [u["action"] for u in body["updated"]] == [14, 27]
    stored = client.get(f"{API}/demonstrations/{body['id']}").json()
    assert stored["sequence"] == [24, 14, 27]


@pytest.mark.parametrize(
    ("body", "location", "fragment"),
    [
        ({"object": "banana", "sequence": [24, 14], "subject": "S"}, ["body", "object"], "ball"),
        ({"object": "ball", "sequence": [24, 99], "subject": "S"}, ["body", "sequence", 1], "1-33"),
        ({"object": "ball", "sequence": [0, 14], "subject": "S"}, ["body", "sequence", 0], "1-33"),
        ({"object": "ball", "sequence": [-3, 14], "subject": "S"}, ["body", "sequence", 0], "1-33"),
        ({"object": "ball", "sequence": [24], "subject": "S"}, ["body", "sequence"], "at least 2"),
        ({"object": "ball", "sequence": [1, 2, 3, 4, 5, 6, 7], "subject": "S"},
         ["body", "sequence"], "at most 6"),
        ({"object": "ball", "sequence": [24, 14, 24], "subject": "S"}, ["body", "sequence"],
         "different"),
        ({"object": "ball", "sequence": [24, 14], "subject": "  "}, ["body", "subject"], "empty"),
        ({"object": "ball", "sequence": [24, 14.5], "subject": "S"}, ["body", "sequence", 1], ""),
        ({"object": "ball", "sequence": [24, "14"], "subject": "S"}, ["body", "sequence", 1], ""),
        ({"object": "ball", "sequence": [24, True], "subject": "S"}, ["body", "sequence", 1], ""),
        ({"object": "ball", "sequence": "24-14", "subject": "S"}, ["body", "sequence"], ""),
        ({"object": "ball", "subject": "S"}, ["body", "sequence"], ""),
        ({"object": "ball", "sequence": [24, 14], "subject": "S", "extra": 1},
         ["body", "extra"], ""),
    ],
)
def test_bad_input_is_a_422_naming_the_field_and_stores_nothing(
    client: TestClient, body, location, fragment
) -> None:
    response = client.post(f"{API}/demonstrations", json=body)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"][0]
    assert detail["loc"] == location
    assert fragment in detail["msg"]
    assert client.get(f"{API}/demonstrations").json()["total"] == 0
    assert all(r["count"] == 0 for r in _q_rows(client).values())


def test_malformed_json_is_a_422(client: TestClient) -> None:
    response = client.post(f"{API}/demonstrations", content=b"{not json",
                           headers={"content-type": "application/json"})
    assert response.status_code == 422


def test_unknown_demonstration_is_a_404(client: TestClient) -> None:
    assert client.get(f"{API}/demonstrations/12345").status_code == 404
    response = client.delete(f"{API}/demonstrations/12345")
    assert response.status_code == 404
    assert response.json()["detail"][0]["loc"] == ["path", "demonstration_id"]
    assert client.get(f"{API}/demonstrations/abc").status_code == 422


def test_a_write_checks_against_the_model_another_writer_committed_just_before(
        client: TestClient, database_url: str) -> None:
    """The cache is at the stored revision, then another process lowers the horizon (by SQL,
    past this one's cache): the next demonstration is checked against the new horizon."""
    from sqlalchemy import update

    from app.db.engine import session_scope
    from app.db.tables import HyperparametersRow

    assert _post(client, [24, 14, 27]).status_code == 201  # the cache is current
    with session_scope(database_url, write=True) as session:
        session.execute(update(HyperparametersRow).values(
            horizon=2, revision=HyperparametersRow.revision + 1))
    response = _post(client, [24, 14, 29, 27])
    assert response.status_code == 422, response.text
    assert _post(client, [24, 27]).status_code == 201
