"""The Grasp Transition Graph and its groups (paper Fig. 6), with a layout to draw it.

Object independent or of one object, in ids for the API, the CLI and the figures.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, Field

from app.model.graph import GraspGroups, find_grasp_groups, transition_adjacency
from app.model.graph_layout import group_layout
from app.model.taxonomy import CLASS_OF_CODE
from app.services.lab.catalog import Catalog
from app.services.lab.state import LabSnapshot


class GraphNodePublic(BaseModel):
    """A grasp in the drawing: its group ('A' for the hubs, then 'B', 'C', ...) and position.

    The position is x, y in [0, 1], y downwards.
    """

    id: int
    name: str
    category: str
    group: str
    x: float
    y: float


class GraphEdgePublic(BaseModel):
    """A pair of grasps with a possible transition either way, and the class each way."""

    first: int
    second: int
    forward: str
    backward: str


class TransitionGraphPublic(BaseModel):
    """The Grasp Transition Graph of Fig. 6 (object independent) or of one object.

    The hubs (groupA) are group 'A' when there are any, the other groups follow as 'B', 'C', ...
    """

    object: str | None
    hubs: list[int] = Field(description="groupA of the paper: grasps linked to every group")
    groups: dict[str, list[int]] = Field(description="'A' (the hubs, if any), 'B', 'C', ...")
    nodes: list[GraphNodePublic]
    edges: list[GraphEdgePublic]


def transition_graph(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> TransitionGraphPublic:
    """The graph of possible transitions, its groups (Fig. 6) and a layout to draw it.

    Without an object it is the object-independent graph of III-A.1: expert classes with the
    all-object overrides, at the current class probabilities. With one, it is that object's
    graph: the grasps the object rules out and their transitions removed (P of II-A, eqs.
    10-11)."""
    catalog = snapshot.catalog
    if object_id is None:
        codes = snapshot.general_class_codes
        possible = snapshot.hyperparameters.class_probabilities()[codes] > 0
    else:
        m = catalog.index_of_object(object_id, ("query", "object"))
        codes = snapshot.class_codes[m]
        possible = snapshot.model.success[m] > 0
    np.fill_diagonal(possible, False)
    adjacency = transition_adjacency(possible.astype(np.float64))
    groups = _grasp_groups(catalog, adjacency)
    labels = _group_labels(groups)
    group_of = {grasp: label for label, members in labels.items() for grasp in members}
    positions = group_layout(groups)
    left_out = [g.id for g in catalog.grasps if g.id not in positions]
    for k, grasp in enumerate(left_out):  # a row along the bottom
        positions[grasp] = (0.04 + 0.92 * (k + 0.5) / len(left_out), 0.985)
    nodes = [GraphNodePublic(id=g.id, name=g.name, category=g.category,
                             group=group_of.get(g.id, ""), x=positions[g.id][0],
                             y=positions[g.id][1])
             for g in catalog.grasps]
    edges = [
        GraphEdgePublic(first=catalog.grasps[i].id, second=catalog.grasps[j].id,
                        forward=_class_name(codes, possible, i, j),
                        backward=_class_name(codes, possible, j, i))
        for i, j in np.argwhere(np.triu(adjacency)).tolist()
    ]
    return TransitionGraphPublic(object=object_id, hubs=list(groups.hubs), groups=labels,
                                 nodes=nodes, edges=edges)


def _grasp_groups(catalog: Catalog, adjacency: np.ndarray) -> GraspGroups:
    """The hubs and groups in grasp ids.

    Grasps without any transition (ruled out for the object) belong to none: the finder runs on
    the others (its ids are 1-based positions among them).
    """
    kept = np.flatnonzero(adjacency.any(axis=1))
    found = find_grasp_groups(adjacency[np.ix_(kept, kept)])
    ids = [catalog.grasps[i].id for i in kept]
    return GraspGroups(tuple(ids[k - 1] for k in found.hubs),
                       tuple(tuple(ids[k - 1] for k in g) for g in found.groups))


def _group_labels(groups: GraspGroups) -> dict[str, list[int]]:
    """'A' for the hubs if there are any, then 'B', 'C', ... (or 'A', 'B', ... without hubs)."""
    labels = {"A": list(groups.hubs)} if groups.hubs else {}
    first = ord("B") if groups.hubs else ord("A")
    for k, group in enumerate(groups.groups):
        labels[chr(first + k)] = list(group)
    return labels


def _class_name(codes: np.ndarray, possible: np.ndarray, start: int, end: int) -> str:
    """The expert class of start -> end, or impossible where its p is 0."""
    return CLASS_OF_CODE[int(codes[start, end])].value if possible[start, end] else "impossible"
