"""The Grasp Transition Graph with its groups (paper Fig. 6)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import SnapshotDep
from app.services import graph
from app.services.graph import TransitionGraphPublic
from app.services.limits import MAX_OBJECT_ID_LENGTH

router = APIRouter(tags=["progress"])


@router.get("/graph", response_model=TransitionGraphPublic)
def transition_graph(
    snapshot: SnapshotDep,
    object: Annotated[str | None, Query(max_length=MAX_OBJECT_ID_LENGTH,
                                        description="omit for Fig. 6")] = None,
) -> TransitionGraphPublic:
    """The Grasp Transition Graph with its groups and a layout (Fig. 6; per object if given)."""
    return graph.transition_graph(snapshot, object_id=object)
