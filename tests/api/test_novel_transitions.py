"""Novel transitions: a move subjects make that the classes call impossible stays
in the learned policy, is never a step of a plan in any order, and waits in the expert's review
queue (GET /transitions/novel) until the expert gives the cell a class."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.model.planning.table import PLAN_ORDERS

API = "/api/v1"
#: Medium Wrap on the bottle's body -> Palmar Pinch on its neck and cap is impossible: a slide
#: and two movements besides while the grip is loose (slide_and_regrasp).
NOVEL = (3, 9)
OBJECT = "bottle"


def _record(client: TestClient, sequence: list[int], subject: str) -> int:
    response = client.post(f"{API}/demonstrations", json={
        "object": OBJECT, "sequence": sequence, "subject": subject})
    assert response.status_code == 201, response.text
    return response.json()["id"]


def _plans(client: TestClient, order: str, policy: str = "learned") -> list[list[int]]:
    body = client.get(f"{API}/plan", params={"start": NOVEL[0], "goal": NOVEL[1],
                                             "object": OBJECT, "k": 5, "order": order,
                                             "policy": policy}).json()
    assert all(s["success_probability"] > 0 for s in body["sequences"])
    return [s["grasps"] for s in body["sequences"]]


def test_a_novel_move_is_queued_for_review_and_never_planned(client: TestClient) -> None:
    cell = {(t["from"], t["to"]): t for t in client.get(
        f"{API}/transitions", params={"object": OBJECT}).json()}[NOVEL]
    assert (cell["class"], cell["p"]) == ("impossible", 0.0)
    assert client.get(f"{API}/transitions/novel", params={"object": OBJECT}).json() == []
    ids = [_record(client, list(NOVEL), f"S{k % 2}") for k in range(13)]
    _record(client, [3, 2, 9], "S2")  # not novel: two possible moves
    queue = client.get(f"{API}/transitions/novel", params={"object": OBJECT}).json()
    assert [(q["from"], q["to"], q["demonstrations"], q["subjects"], q["class"], q["rule"])
            for q in queue] == [(3, 9, 13, ["S0", "S1"], "impossible", "slide_and_regrasp")]
    assert client.get(f"{API}/transitions/novel").json() == queue  # every object
    rows = client.get(f"{API}/policy/export").json()["policy"]
    learned = next(r for r in rows if (r["object"], r["state"], r["goal"], r["action"])
                   == (OBJECT, 3, 9, 9))
    assert learned["count"] == 13 and learned["q_learned"] > 0.25  # subjects' habit is kept
    for order in PLAN_ORDERS:
        plans = _plans(client, order)
        assert plans and all(NOVEL not in zip(p, p[1:]) for p in plans)
    # A retracted demonstration leaves the queue's counts.
    assert client.delete(f"{API}/demonstrations/{ids[0]}",
                         params={"reason": "wrong object"}).status_code in (200, 204)
    [again] = client.get(f"{API}/transitions/novel", params={"object": OBJECT}).json()
    assert again["demonstrations"] == 12


def test_the_expert_gives_a_reviewed_novel_move_a_class(client: TestClient) -> None:
    for k in range(13):
        _record(client, list(NOVEL), f"S{k}")
    response = client.put(f"{API}/transitions/{NOVEL[0]}/{NOVEL[1]}", json={
        "class": "complex", "object": OBJECT, "reason": "subjects slide and pinch in one go"})
    assert response.status_code == 200, response.text
    assert client.get(f"{API}/transitions/novel", params={"object": OBJECT}).json() == []
    assert list(NOVEL) in _plans(client, "likelihood")


def test_the_queue_names_a_bad_object(client: TestClient) -> None:
    response = client.get(f"{API}/transitions/novel", params={"object": "anvil"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["query", "object"]
