"""GET /progress/entropy, /progress/changed-plans, /progress/subjects and /graph."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.model.graph import find_grasp_groups, transition_adjacency

API = "/api/v1"


def _record(client: TestClient, sequence: list[int], subject: str, obj: str = "ball") -> int:
    response = client.post(f"{API}/demonstrations",
                           json={"object": obj, "sequence": sequence, "subject": subject})
    assert response.status_code == 201, response.text
    return int(response.json()["id"])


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
        _record(client, runner_up, subject)
    report = client.get(f"{API}/progress/entropy", params={"object": "ball"}).json()
    assert report["changed"] >= len(runner_up) - 1
    assert sum(report["difference"]["counts"]) == report["changed"]
    changes = client.get(f"{API}/progress/changed-plans", params={"object": "ball"}).json()
    mine = [c for c in changes if (c["start"], c["goal"]) == (start, goal)]
    assert mine and mine[0]["initial"]["grasps"] == best
    assert mine[0]["learned"]["grasps"] == runner_up == _top_plan(client, start, goal)[0]


def test_subject_counts_keep_retracted_apart(client: TestClient) -> None:
    first = _record(client, [24, 14, 27], "S1")
    _record(client, [24, 14, 27], "S1")
    _record(client, [24, 14, 27], "S2", obj="pen")
    assert client.delete(f"{API}/demonstrations/{first}").status_code == 200
    counts = client.get(f"{API}/progress/subjects").json()
    assert counts == [{"subject": "S1", "demonstrations": 1, "retracted": 1},
                      {"subject": "S2", "demonstrations": 1, "retracted": 0}]
    pen = client.get(f"{API}/progress/subjects", params={"object": "pen"}).json()
    assert pen == [{"subject": "S2", "demonstrations": 1, "retracted": 0}]


def test_subject_counts_need_a_token(anonymous_client: TestClient) -> None:
    assert anonymous_client.get(f"{API}/progress/subjects").status_code == 401


def test_the_graph_has_the_groups_the_finder_gives(client: TestClient) -> None:
    graph = client.get(f"{API}/graph").json()
    assert graph["object"] is None and len(graph["nodes"]) == 33
    groups = graph["groups"]
    assert sorted(g for members in groups.values() for g in members) == list(range(1, 34))
    found = find_grasp_groups(transition_adjacency(_matrix(graph)))
    labels = "BCDEFGHIJ" if found.hubs else "ABCDEFGHI"
    assert graph["hubs"] == list(found.hubs)
    assert [groups[label] for label in labels[:len(found.groups)]] == [
        list(g) for g in found.groups]
    # The reviewed seed's graph has no hubs joined to separate groups (seed_data/README.md).
    assert graph["hubs"] == [] and groups == {"A": list(range(1, 34))}
    assert all(0 <= n["x"] <= 1 and 0 <= n["y"] <= 1 for n in graph["nodes"])
    classes = {e["forward"] for e in graph["edges"]} | {e["backward"] for e in graph["edges"]}
    assert classes <= {"easy", "complex", "impossible"}


def _matrix(graph: dict) -> list[list[float]]:
    matrix = [[0.0] * 33 for _ in range(33)]
    for edge in graph["edges"]:
        matrix[edge["first"] - 1][edge["second"] - 1] = 1.0
    return matrix


def test_an_object_graph_leaves_out_its_impossible_grasps(client: TestClient) -> None:
    ball = next(o for o in client.get(f"{API}/objects").json() if o["id"] == "ball")
    graph = client.get(f"{API}/graph", params={"object": "ball"}).json()
    out = {n["id"] for n in graph["nodes"] if n["group"] == ""}
    assert out == set(ball["infeasible_grasps"])
    assert not any({e["first"], e["second"]} & out for e in graph["edges"])


def test_unknown_objects_are_422(client: TestClient) -> None:
    for path in ("progress/entropy", "progress/changed-plans", "graph"):
        response = client.get(f"{API}/{path}", params={"object": "spoon"})
        assert response.status_code == 422
        assert response.json()["detail"][0]["loc"] == ["query", "object"]


def test_the_page_graph_has_the_groups_inhand_graph_draws(client: TestClient,
                                                          database_url: str) -> None:
    from app.services import graph as graph_service
    from app.services.lab_state import lab_cache

    groups = graph_service.transition_graph(lab_cache(database_url).current()).groups
    page = client.get(f"{API}/graph").json()
    assert page["hubs"] == list(groups.hubs)
    labels = "BCDEFGHIJ" if groups.hubs else "ABCDEFGHI"
    assert [page["groups"][label] for label in labels[:len(groups.groups)]] == [
        list(g) for g in groups.groups]
