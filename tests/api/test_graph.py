"""GET /graph: the Grasp Transition Graph and its groups (Fig. 6), object independent or of
one object."""

from __future__ import annotations

import numpy as np
from fastapi.testclient import TestClient

from app.model.graph import GraspGroups, find_grasp_groups, transition_adjacency
from app.model.taxonomy import PAPER_CLASS_PROBABILITIES
from app.seed import load_seed
from tests.api.lab import API


def _labelled(groups: GraspGroups) -> list[str]:
    """The API's labels of the finder's groups: 'A' is the hubs' when there are any."""
    return list("BCDEFGHIJ" if groups.hubs else "ABCDEFGHI")[:len(groups.groups)]


def test_the_graph_has_the_groups_the_finder_gives(client: TestClient) -> None:
    graph = client.get(f"{API}/graph").json()
    assert graph["object"] is None and len(graph["nodes"]) == 33
    groups = graph["groups"]
    assert sorted(g for members in groups.values() for g in members) == list(range(1, 34))
    found = find_grasp_groups(transition_adjacency(_matrix(graph)))
    assert graph["hubs"] == list(found.hubs)
    assert [groups[label] for label in _labelled(found)] == [list(g) for g in found.groups]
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


def test_the_page_graph_has_the_groups_of_the_expert_classes(client: TestClient) -> None:
    seed = load_seed()
    ids = [g.id for g in seed.grasps]
    p = np.array([[PAPER_CLASS_PROBABILITIES[seed.classes[a, b]] if a != b else 0.0
                   for b in ids] for a in ids])
    groups = find_grasp_groups(transition_adjacency(p))
    page = client.get(f"{API}/graph").json()
    assert page["hubs"] == list(groups.hubs)
    assert [page["groups"][label] for label in _labelled(groups)] == [
        list(g) for g in groups.groups]
