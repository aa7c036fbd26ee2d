"""GET /grasps, /objects, /transitions; PUT /transitions/{from}/{to}."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_grasps_are_the_33_of_the_feix_taxonomy(client: TestClient) -> None:
    grasps = client.get("/api/v1/grasps").json()
    assert [g["id"] for g in grasps] == list(range(1, 34))
    assert grasps[0]["name"] == "Large Diameter"
    assert grasps[32]["name"] == "Inferior Pincer"


def test_objects_are_the_papers_nine(client: TestClient) -> None:
    ids = [o["id"] for o in client.get("/api/v1/objects").json()]
    assert ids == ["key", "mug_handle", "mug_body", "pen", "phone", "ball", "ladle", "book",
                   "bottle"]


def test_transitions_of_one_object_have_class_p_and_override_flag(client: TestClient) -> None:
    rows = client.get("/api/v1/transitions", params={"object": "ball"}).json()
    assert len(rows) == 33 * 32
    probabilities = {"easy": 0.8, "complex": 0.2, "impossible": 0.0}
    ball = {o["id"]: o for o in client.get("/api/v1/objects").json()}["ball"]
    for row in rows:
        assert set(row) == {"object", "from", "to", "class", "p", "overridden", "rule"}
        blocked = row["from"] in ball["infeasible_grasps"] or row["to"] in ball["infeasible_grasps"]
        assert row["p"] == probabilities[row["class"]]
        assert (row["rule"] == "infeasible_grasp") == blocked
    rules = {(r["from"], r["to"]): r["rule"] for r in rows}
    assert rules[13, 14] == "single_movement" and rules[14, 26] == "several_movements"
    assert rules[11, 13] == "single_movement"


def test_objects_list_their_parts_and_the_grasps_that_hold_them(client: TestClient) -> None:
    objects = {o["id"]: o for o in client.get("/api/v1/objects").json()}
    bottle = {p["name"]: (p["grasps"], p["adjacent"]) for p in objects["bottle"]["parts"]}
    assert bottle == {"body": ([3, 4], ["neck and cap"]),
                      "neck and cap": ([2, 7, 8, 9, 14, 27, 31], ["body"])}
    for o in objects.values():
        held = {g for p in o["parts"] for g in p["grasps"]}
        assert sorted(set(range(1, 34)) - held) == o["infeasible_grasps"]
    rows = client.get("/api/v1/transitions", params={"object": "bottle"}).json()
    cells = {(r["from"], r["to"]): (r["class"], r["p"], r["rule"]) for r in rows}
    assert cells[3, 9] == ("impossible", 0.0, "slide_and_regrasp")
    assert cells[3, 2] == ("complex", 0.2, "part_slide")
    mug = {(r["from"], r["to"]): r["rule"] for r in client.get(
        "/api/v1/transitions", params={"object": "mug_body"}).json()}
    assert mug[1, 12] == "parts_apart"


def test_grasps_carry_the_attributes_the_rules_use(client: TestClient) -> None:
    grasps = client.get("/api/v1/grasps").json()
    hook = grasps[14]
    assert (hook["name"], hook["opposition"], hook["palm_contact"], hook["thumb_contact"],
            hook["finger_posture"]) == ("Fixed Hook", "palm", False, False, "curled")
    assert {(g["object_shape"], g["aperture"]) for g in grasps[:3]} == {
        ("cylinder", "70-120"), ("cylinder", "8-35"), ("cylinder", "35-70")}


def test_unknown_object_is_a_422_naming_the_field(client: TestClient) -> None:
    response = client.get("/api/v1/transitions", params={"object": "banana"})
    assert response.status_code == 422
    detail = response.json()["detail"][0]
    assert detail["loc"] == ["query", "object"]
    assert "ball" in detail["msg"]


def test_override_changes_p_and_rebuilds_the_prior(client: TestClient) -> None:
    before = client.get("/api/v1/plan", params={"start": 13, "goal": 14, "object": "ball"}).json()
    response = client.put("/api/v1/transitions/13/14",
                          json={"class": "impossible", "object": "ball", "reason": "test"})
    assert response.status_code == 200, response.text
    assert response.json()["class"] == "impossible"
    rows = client.get("/api/v1/transitions", params={"object": "ball"}).json()
    cell = next(r for r in rows if r["from"] == 13 and r["to"] == 14)
    assert cell["p"] == 0.0 and cell["overridden"] is True and cell["rule"] == "object_override"
    other = client.get("/api/v1/transitions", params={"object": "pen"}).json()
    assert next(r for r in other if r["from"] == 13 and r["to"] == 14)["overridden"] is False
    after = client.get("/api/v1/plan", params={"start": 13, "goal": 14, "object": "ball"}).json()
    assert before["sequences"][0]["grasps"] == [13, 14]
    assert after["sequences"][0]["grasps"] != [13, 14]


def test_override_rejects_bad_class_and_same_grasp(client: TestClient) -> None:
    bad = client.put("/api/v1/transitions/24/14", json={"class": "trivial"})
    assert bad.status_code == 422
    assert bad.json()["detail"][0]["loc"][-1] == "class"
    same = client.put("/api/v1/transitions/24/24", json={"class": "easy"})
    assert same.status_code == 422
    unknown = client.put("/api/v1/transitions/24/99", json={"class": "easy"})
    assert unknown.status_code == 422 and "1-33" in unknown.json()["detail"][0]["msg"]
