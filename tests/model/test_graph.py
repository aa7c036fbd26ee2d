"""The Grasp Transition Graph and its hub/group finder (Fig. 6) on hand-made graphs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_array_equal

from app.model.graph import (
    GraphEdge,
    GraspGroups,
    find_grasp_groups,
    graph_edges,
    is_clique,
    transition_adjacency,
)
from app.model.taxonomy import TransitionClass

EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE


def graph(n_grasps: int, edges: list[tuple[int, int]]) -> np.ndarray:
    """The adjacency (N, N) of undirected edges between grasp ids."""
    adjacency = np.zeros((n_grasps, n_grasps), dtype=bool)
    for a, b in edges:
        adjacency[a - 1, b - 1] = adjacency[b - 1, a - 1] = True
    return adjacency


def test_adjacency_joins_grasps_with_a_possible_transition_either_way() -> None:
    p = np.array([[0.5, 0.8, 0.0], [0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    assert_array_equal(
        transition_adjacency(p),
        [[False, True, True], [True, False, False], [True, False, False]],
    )


def test_a_star_has_its_centre_as_hub() -> None:
    groups = find_grasp_groups(graph(4, [(1, 2), (1, 3), (1, 4)]))
    assert groups == GraspGroups(hubs=(1,), groups=((2,), (3,), (4,)))


def test_a_path_is_split_at_its_middle() -> None:
    assert find_grasp_groups(graph(3, [(1, 2), (2, 3)])) == GraspGroups((2,), ((1,), (3,)))


def test_two_hubs_are_needed_when_one_leaves_the_graph_connected() -> None:
    # Removing 1 alone leaves 3 - 2 - 4 connected through the other hub.
    adjacency = graph(4, [(1, 2), (1, 3), (1, 4), (2, 3), (2, 4)])
    assert find_grasp_groups(adjacency) == GraspGroups((1, 2), ((3,), (4,)))


def test_hubs_with_a_clique_and_two_smaller_groups() -> None:
    # Hubs 1, 2 reach the clique {3, 4, 5} (groupB), the pair {6, 7} and the single 8.
    clique = [(3, 4), (3, 5), (4, 5)]
    hub_edges = [(1, 2)] + [(h, g) for h in (1, 2) for g in (3, 4, 5, 6, 7, 8)]
    adjacency = graph(8, clique + [(6, 7)] + hub_edges)
    groups = find_grasp_groups(adjacency)
    assert groups == GraspGroups((1, 2), ((3, 4, 5), (6, 7), (8,)))
    assert [is_clique(adjacency, g) for g in groups.groups] == [True, True, True]


def test_a_complete_graph_has_no_hubs() -> None:
    adjacency = ~np.eye(4, dtype=bool)
    assert find_grasp_groups(adjacency) == GraspGroups((), ((1, 2, 3, 4),))


def test_a_hub_must_touch_every_group() -> None:
    # 1 has the highest degree but does not reach the pair {5, 6}: no hub structure.
    adjacency = graph(6, [(1, 2), (1, 3), (1, 4), (5, 6)])
    assert find_grasp_groups(adjacency) == GraspGroups((), ((1, 2, 3, 4), (5, 6)))


def test_the_finder_rejects_an_asymmetric_adjacency() -> None:
    adjacency = np.zeros((2, 2), dtype=bool)
    adjacency[0, 1] = True
    with pytest.raises(ValueError, match="symmetric"):
        find_grasp_groups(adjacency)


def test_is_clique() -> None:
    adjacency = graph(4, [(1, 2), (2, 3), (1, 3), (3, 4)])
    assert is_clique(adjacency, (1, 2, 3))
    assert not is_clique(adjacency, (2, 3, 4))
    assert is_clique(adjacency, (4,))


def test_graph_edges_keep_pairs_possible_in_some_direction() -> None:
    classes = {(1, 2): EASY, (2, 1): COMPLEX, (1, 3): IMPOSSIBLE, (3, 1): IMPOSSIBLE,
               (2, 3): IMPOSSIBLE, (3, 2): EASY, (3, 4): COMPLEX}
    assert graph_edges(classes) == (
        GraphEdge(1, 2, EASY, COMPLEX),
        GraphEdge(2, 3, IMPOSSIBLE, EASY),
        GraphEdge(3, 4, COMPLEX, IMPOSSIBLE),
    )


@st.composite
def hubs_and_groups(draw: st.DrawFn) -> tuple[np.ndarray, set[int], set[frozenset[int]]]:
    """A graph of 1-3 hubs joined to everything and 2-4 connected groups, ids shuffled."""
    n_hubs = draw(st.integers(1, 3))
    sizes = draw(st.lists(st.integers(1, 5), min_size=2, max_size=4))
    n_grasps = n_hubs + sum(sizes)
    ids = draw(st.permutations(range(1, n_grasps + 1)))
    hubs, rest = list(ids[:n_hubs]), list(ids[n_hubs:])
    edges = [(h, g) for h in hubs for g in ids if g != h]
    groups = []
    for size in sizes:
        members, rest = rest[:size], rest[size:]
        groups.append(frozenset(members))
        edges += list(zip(members, members[1:], strict=False))  # a path keeps it connected
        pairs = [(a, b) for a in members for b in members if a < b]
        edges += draw(st.lists(st.sampled_from(pairs), max_size=6)) if pairs else []
    return graph(n_grasps, edges), set(hubs), set(groups)


@given(hubs_and_groups())
def test_the_finder_recovers_hubs_joined_to_connected_groups(
    case: tuple[np.ndarray, set[int], set[frozenset[int]]],
) -> None:
    adjacency, hubs, groups = case
    found = find_grasp_groups(adjacency)
    assert set(found.hubs) == hubs
    assert {frozenset(g) for g in found.groups} == groups


@st.composite
def random_graphs(draw: st.DrawFn) -> np.ndarray:
    """Any symmetric adjacency without self-loops on 1-9 grasps."""
    n_grasps = draw(st.integers(1, 9))
    upper = np.triu(draw(arrays(np.bool_, (n_grasps, n_grasps))), k=1)
    return upper | upper.T


@given(random_graphs())
def test_groups_partition_the_non_hubs_and_hubs_touch_every_group(adjacency: np.ndarray) -> None:
    found = find_grasp_groups(adjacency)
    members = [g for group in found.groups for g in group]
    assert sorted(members + list(found.hubs)) == list(range(1, len(adjacency) + 1))
    for a, group in enumerate(found.groups):
        for other in found.groups[a + 1:]:
            assert not adjacency[np.ix_([g - 1 for g in group], [g - 1 for g in other])].any()
        for hub in found.hubs:
            assert adjacency[hub - 1, [g - 1 for g in group]].any()
    if found.hubs:
        assert len(found.groups) >= 2
    assert found == find_grasp_groups(adjacency.copy())
