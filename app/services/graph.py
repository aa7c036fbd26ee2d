"""The object-independent Grasp Transition Graph and its groups (paper Fig. 6)."""

from __future__ import annotations

from dataclasses import dataclass

from app.model.graph import (
    GraphEdge,
    GraspGroups,
    find_grasp_groups,
    graph_edges,
    transition_adjacency,
)
from app.model.taxonomy import CLASS_OF_CODE
from app.services.lab_state import LabSnapshot


@dataclass(frozen=True, slots=True)
class TransitionGraph:
    """Groups found from the graph itself and its edges, in grasp ids."""

    groups: GraspGroups
    edges: tuple[GraphEdge, ...]


def transition_graph(snapshot: LabSnapshot) -> TransitionGraph:
    """The graph of the expert classes (with all-object overrides) at the current p."""
    codes = snapshot.general_class_codes
    probabilities = snapshot.hyperparameters.class_probabilities()[codes]
    probabilities[range(len(codes)), range(len(codes))] = 0.0
    ids = [g.id for g in snapshot.catalog.grasps]
    classes = {
        (ids[i], ids[j]): CLASS_OF_CODE[int(codes[i, j])]
        for i in range(len(ids))
        for j in range(len(ids))
        if i != j
    }
    return TransitionGraph(
        groups=find_grasp_groups(transition_adjacency(probabilities)), edges=graph_edges(classes)
    )
