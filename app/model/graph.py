"""The object-independent Grasp Transition Graph (paper Fig. 6, IV) and its groups of grasps.

Nodes are the grasps; an undirected edge joins g_i and g_j when p_ij > 0 or p_ji > 0 (III-A.1).
The paper finds four groups in it: groupA, whose grasps each connect to grasps of every other
group (the hubs, "key grasps for in-hand manipulation"), and groups B, C, D, whose grasps
connect to no other group but A (B's grasps moreover all connect to each other).

`find_grasp_groups` recovers that structure from the adjacency alone, deterministically:
rank the grasps by degree, highest first, ties by lower id; for k = 1, 2, ..., N - 2 take the
k first as candidate hubs H and accept the first k for which G - H has at least two connected
components and every hub is adjacent to every one of them. The groups are those components.
If no k qualifies there are no hubs and the groups are the connected components of G. The
method assumes that hubs have the highest degrees, as they must when each one reaches every
group. Results are in grasp ids (index + 1), like the paper's figure.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.taxonomy import TransitionClass, grasp_id, grasp_index


@dataclass(frozen=True)
class GraspGroups:
    """Hub grasp ids (groupA) and the other groups of grasp ids (Fig. 6), each sorted.

    Groups ordered by size, largest first, then by lowest id.
    """

    hubs: tuple[int, ...]
    groups: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class GraphEdge:
    """An edge of the Grasp Transition Graph between grasp ids first < second, with both classes.

    The class of first -> second (forward) and of second -> first (backward).
    """

    first: int
    second: int
    forward: TransitionClass
    backward: TransitionClass


def transition_adjacency(probabilities: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Given p (N, N), return the graph's adjacency (N, N): p_ij > 0 or p_ji > 0, i != j."""
    positive = np.asarray(probabilities) > 0
    adjacency = positive | positive.T
    np.fill_diagonal(adjacency, False)
    return adjacency


def _components(adjacency: NDArray[np.bool_], nodes: Iterable[int]) -> list[tuple[int, ...]]:
    """The connected components of the graph that adjacency (N, N) induces on the given nodes.

    Each sorted, in order of their lowest index.
    """
    remaining = set(nodes)
    components = []
    while remaining:
        start = min(remaining)
        component, frontier = {start}, [start]
        while frontier:
            node = frontier.pop()
            for neighbour in np.flatnonzero(adjacency[node]).tolist():
                if neighbour in remaining and neighbour not in component:
                    component.add(neighbour)
                    frontier.append(neighbour)
        remaining -= component
        components.append(tuple(sorted(component)))
    return components


def _to_groups(hubs: Iterable[int], components: list[tuple[int, ...]]) -> GraspGroups:
    """Given hub indices and components of indices, return them as GraspGroups of grasp ids."""
    groups = sorted(
        (tuple(grasp_id(i) for i in component) for component in components),
        key=lambda group: (-len(group), group[0]),
    )
    return GraspGroups(hubs=tuple(sorted(grasp_id(i) for i in hubs)), groups=tuple(groups))


def find_grasp_groups(adjacency: NDArray[np.bool_]) -> GraspGroups:
    """Given the adjacency (N, N), return the hubs and the groups of Fig. 6 (see module doc)."""
    adjacency = np.asarray(adjacency, dtype=bool)
    n_grasps = adjacency.shape[0]
    if adjacency.shape != (n_grasps, n_grasps) or (adjacency != adjacency.T).any():
        raise ValueError(f"adjacency must be square and symmetric, got shape {adjacency.shape}")
    degree = adjacency.sum(axis=1)
    ranking = sorted(range(n_grasps), key=lambda i: (-degree[i], i))
    for k in range(1, n_grasps - 1):
        hubs = ranking[:k]
        components = _components(adjacency, ranking[k:])
        if len(components) >= 2 and all(
            adjacency[np.ix_(hubs, component)].any(axis=1).all() for component in components
        ):
            return _to_groups(hubs, components)
    return _to_groups((), _components(adjacency, range(n_grasps)))


def is_clique(adjacency: NDArray[np.bool_], grasp_ids: Iterable[int]) -> bool:
    """Whether the given grasps are all connected to each other, as groupB's are (Fig. 6)."""
    indices = [grasp_index(g) for g in grasp_ids]
    block = np.asarray(adjacency, dtype=bool)[np.ix_(indices, indices)]
    return bool((block | np.eye(len(indices), dtype=bool)).all())


def graph_edges(classes: Mapping[tuple[int, int], TransitionClass]) -> tuple[GraphEdge, ...]:
    """The graph's edges: pairs with a possible transition either way, sorted, for a renderer.

    Given the class of ordered pairs of grasp ids (absent pairs count as impossible).
    """
    impossible = TransitionClass.IMPOSSIBLE
    pairs = sorted({(min(pair), max(pair)) for pair in classes if pair[0] != pair[1]})
    edges = []
    for first, second in pairs:
        forward = classes.get((first, second), impossible)
        backward = classes.get((second, first), impossible)
        if forward is not impossible or backward is not impossible:
            edges.append(GraphEdge(first, second, forward, backward))
    return tuple(edges)
