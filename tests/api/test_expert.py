"""The expert's page API: the class matrix with rules and movements, what an override would
change (checked against the lab after storing it), undo, and the audit of both."""

from __future__ import annotations

from fastapi.testclient import TestClient
from sqlalchemy import select

from app.db.engine import session_scope
from app.db.tables import TransitionOverrideRow, WriteLogRow

API = "/api/v1"


def ball_matrix(client: TestClient) -> dict:
    response = client.get(f"{API}/transitions/matrix", params={"object": "ball"})
    assert response.status_code == 200, response.text
    return response.json()


def cell(matrix: dict, source: int, target: int, field: str):  # noqa: ANN201
    ids = matrix["grasps"]
    return matrix[field][ids.index(source)][ids.index(target)]


def test_the_matrix_gives_every_cell_its_class_rule_and_movements(client):
    matrix = ball_matrix(client)
    assert len(matrix["grasps"]) == 33 and all(len(row) == 33 for row in matrix["classes"])
    assert cell(matrix, 24, 24, "classes") is None  # a hold, not a transition
    listed = {(t["from"], t["to"]): t for t in
              client.get(f"{API}/transitions", params={"object": "ball"}).json()}
    for (source, target), transition in listed.items():
        assert cell(matrix, source, target, "classes") == transition["class"]
        assert cell(matrix, source, target, "rules") == transition["rule"]
    assert cell(matrix, 9, 24, "movements")  # every direct transition has its movements
    assert set(matrix["rule_help"]) >= {r for row in matrix["rules"] for r in row if r}
    assert "single in-hand movement" in matrix["rule_help"]["single_movement"]


def test_an_impact_foretells_what_the_stored_override_does(client):
    impact = client.get(f"{API}/transitions/13/14/impact",
                        params={"object": "ball", "class": "impossible"}).json()
    assert (impact["class_before"], impact["class_after"]) == ("easy", "impossible")
    assert impact["rule_after"] == "object_override" and impact["p_after"] == 0.0
    assert impact["parent_sets_changed"] > 0 and impact["plans_changed"] > 0
    plans = impact["plans"]
    for plan in plans:
        now = client.get(f"{API}/plan", params={"start": plan["start"], "goal": plan["goal"],
                                                "object": "ball"}).json()["sequences"]
        assert now[0]["grasps"] == plan["before"]["grasps"]
    stored = client.put(f"{API}/transitions/13/14", json={
        "class": "impossible", "object": "ball", "reason": "the ball slips"})
    assert stored.status_code == 200, stored.text
    for plan in plans:
        now = client.get(f"{API}/plan", params={"start": plan["start"], "goal": plan["goal"],
                                                "object": "ball"}).json()["sequences"]
        assert (now[0]["grasps"] if now else None) == (plan["after"] and plan["after"]["grasps"])
    assert cell(ball_matrix(client), 13, 14, "rules") == "object_override"
    # The undo foretells the way back, and takes it.
    back = client.get(f"{API}/transitions/13/14/impact", params={"object": "ball"}).json()
    assert (back["class_before"], back["class_after"]) == ("impossible", "easy")
    assert back["plans_changed"] == impact["plans_changed"]
    undone = client.delete(f"{API}/transitions/13/14", params={"object": "ball",
                                                              "reason": "checked again"})
    assert undone.status_code == 200 and undone.json()["class"] == "impossible"
    assert cell(ball_matrix(client), 13, 14, "classes") == "easy"
    for plan in plans:
        now = client.get(f"{API}/plan", params={"start": plan["start"], "goal": plan["goal"],
                                                "object": "ball"}).json()["sequences"]
        assert now[0]["grasps"] == plan["before"]["grasps"]


def test_overrides_and_undos_are_audited_with_reason_and_token(client, database_url):
    client.put(f"{API}/transitions/13/14", json={"class": "complex", "object": "ball",
                                                "reason": "first try"})
    client.put(f"{API}/transitions/13/14", json={"class": "impossible", "object": "ball",
                                                "reason": "second look"})
    client.delete(f"{API}/transitions/13/14", params={"object": "ball", "reason": "wrong"})
    events = client.get(f"{API}/transitions/events", params={"object": "ball"}).json()
    assert [(e["change"], e["class_before"], e["class_after"], e["reason"], e["by"])
            for e in events] == [
        ("undo", "impossible", None, "wrong", "test-admin"),
        ("set", "complex", "impossible", "second look", "test-admin"),
        ("set", None, "complex", "first try", "test-admin")]
    assert client.get(f"{API}/transitions/events", params={"object": "pen"}).json() == []
    with session_scope(database_url) as session:
        actions = [e.action for e in session.scalars(select(WriteLogRow))]
        assert actions[-3:] == ["transition.override", "transition.override",
                                "transition.override.undo"]
        assert session.scalars(select(TransitionOverrideRow).where(
            TransitionOverrideRow.scope == "ball")).all() == []
    matrix = ball_matrix(client)
    assert all(o["scope"] == "*" for o in matrix["overrides"])  # the seed's own stay


def test_bad_cells_name_the_field_and_change_nothing(client):
    assert client.delete(f"{API}/transitions/13/14", params={"object": "ball"}).status_code == 404
    for path, params, field in [
        ("9/9", {"object": "ball"}, "to_grasp"), ("99/9", {"object": "ball"}, "from_grasp"),
        ("13/14", {"object": "anvil"}, "object"),
    ]:
        for method in ("get", "delete"):
            url = f"{API}/transitions/{path}" + ("/impact" if method == "get" else "")
            response = client.request(method.upper(), url, params=params)
            assert response.status_code == 422, (method, path, response.text)
            assert response.json()["detail"][0]["loc"][-1] == field
    assert client.get(f"{API}/transitions/matrix", params={"object": "anvil"}).status_code == 422
    assert client.get(f"{API}/transitions/events").json() == []
