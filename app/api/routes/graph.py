"""The Grasp Transition Graph with its groups (paper Fig. 6)."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import SnapshotDep
from app.api.schemas import ObjectFilter
from app.services import graph
from app.services.graph import TransitionGraphPublic

router = APIRouter(tags=["progress"])


@router.get("/graph", response_model=TransitionGraphPublic)
def transition_graph(
    snapshot: SnapshotDep,
    object: ObjectFilter = None,
) -> TransitionGraphPublic:
    """The Grasp Transition Graph with its groups and a layout (Fig. 6), of one object if given."""
    return graph.transition_graph(snapshot, object_id=object)
