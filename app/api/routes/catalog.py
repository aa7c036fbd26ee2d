"""Grasps, objects and expert transitions."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.contract import error_responses
from app.api.deps import (
    Admin,
    CacheDep,
    KnownObjectFilter,
    ReadSessionDep,
    SnapshotDep,
    WriteSessionDep,
)
from app.api.schemas import (
    GraspPath,
    ObjectFilter,
    ObjectParam,
    TransitionClass,
    TransitionOverrideCreate,
)
from app.api.strict_json import StrictJsonRoute
from app.model.taxonomy import Grasp
from app.services import expert, inference, transitions
from app.services.expert import ExpertMatrixPublic, OverrideEventPublic, OverrideImpactPublic
from app.services.inference import InferredMatrixPublic
from app.services.lab.catalog import ObjectPublic
from app.services.limits import MAX_TEXT_LENGTH
from app.services.transitions import (
    NovelTransitionPublic,
    TransitionOverridePublic,
    TransitionPublic,
)

router = APIRouter(tags=["catalog"], route_class=StrictJsonRoute)


@router.get("/grasps", response_model=list[Grasp])
def list_grasps(snapshot: SnapshotDep) -> list[Grasp]:
    """The 33 grasp types of the Feix taxonomy."""
    return list(snapshot.catalog.grasps)


@router.get("/objects", response_model=list[ObjectPublic])
def list_objects(snapshot: SnapshotDep) -> list[ObjectPublic]:
    """The lab's objects, the grasps impossible for each and the grasps holding each part."""
    return [ObjectPublic.from_object(o) for o in snapshot.catalog.objects]


@router.get("/transitions", response_model=list[TransitionPublic])
def list_transitions(snapshot: SnapshotDep, object: ObjectFilter = None) -> list[TransitionPublic]:
    """Every transition's expert class, success probability p, override flag and deciding rule."""
    return transitions.list_transitions(snapshot, object_id=object)


@router.get("/transitions/novel", response_model=list[NovelTransitionPublic])
def list_novel_transitions(
    session: ReadSessionDep, snapshot: SnapshotDep, object: ObjectFilter = None,
) -> list[NovelTransitionPublic]:
    """The transitions subjects demonstrated that the classes give p = 0, most demonstrated first.

    The expert's review queue (no plan takes them until the expert gives a class).
    """
    return transitions.novel_transitions(session, snapshot, object_id=object)


@router.get("/transitions/matrix", response_model=ExpertMatrixPublic)
def transition_matrix(
    session: ReadSessionDep, snapshot: SnapshotDep, object: ObjectParam,
) -> ExpertMatrixPublic:
    """One object's 33 x 33 classes with their rules and movements, for the Expert page (III-A.1).

    Rows are from, columns to; each cell has its deciding rule and movements, and the overrides
    in force come with them.
    """
    return expert.matrix(session, snapshot, object_id=object)


@router.get("/transitions/inferred", response_model=InferredMatrixPublic)
def inferred_transitions(snapshot: SnapshotDep, object: ObjectParam) -> InferredMatrixPublic:
    """One object's success probabilities inferred from its demonstrations (paper V).

    The p for which q ~ Q*(p) explains them, beside the expert's, with 95 % intervals and the
    cells where the demonstrations disagree with the expert's class.
    """
    return inference.inferred_matrix(snapshot, object_id=object)


@router.get("/transitions/events", response_model=list[OverrideEventPublic])
def override_events(
    session: ReadSessionDep, object: KnownObjectFilter,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> list[OverrideEventPublic]:
    """The audit of override changes (set, undone), newest first: who, when, why."""
    return expert.override_events(session, object_id=object, limit=limit)


@router.get("/transitions/{from_grasp}/{to_grasp}/impact", response_model=OverrideImpactPublic)
def override_impact(
    from_grasp: GraspPath, to_grasp: GraspPath, session: ReadSessionDep, snapshot: SnapshotDep,
    object: ObjectParam,
    transition_class: Annotated[TransitionClass | None, Query(
        alias="class", description="the class to try; omitted: undo the object's override")] = None,
) -> OverrideImpactPublic:
    """What an override of the cell would change in the policy and plans, before it is stored.

    For the object: the learned policy's parent sets and generated plans that change. Beyond
    the schema, 422 unless from != to.
    """
    return expert.override_impact(session, snapshot, object_id=object, from_grasp=from_grasp,
                                  to_grasp=to_grasp, transition_class=transition_class)


@router.put("/transitions/{from_grasp}/{to_grasp}", response_model=TransitionOverridePublic)
def set_override(
    identity: Admin,
    from_grasp: GraspPath,
    to_grasp: GraspPath,
    body: TransitionOverrideCreate,
    session: WriteSessionDep,
    cache: CacheDep,
) -> TransitionOverridePublic:
    """Set an expert override of one transition's class.

    The prior is rebuilt, counts stay. Beyond the schema, 422 unless from != to.
    """
    return transitions.set_override(
        session=session,
        cache=cache,
        from_grasp=from_grasp,
        to_grasp=to_grasp,
        transition_class=body.transition_class,
        object_id=body.object,
        reason=body.reason,
        identity=identity,
    )


@router.delete("/transitions/{from_grasp}/{to_grasp}", response_model=TransitionOverridePublic,
               responses=error_responses(404))
def undo_override(
    identity: Admin,
    from_grasp: GraspPath,
    to_grasp: GraspPath,
    session: WriteSessionDep,
    cache: CacheDep,
    object: ObjectFilter = None,
    reason: Annotated[str, Query(max_length=MAX_TEXT_LENGTH)] = "",
) -> TransitionOverridePublic:
    """Undo an override (of one object, or omitted the all-object one).

    The rules decide the cell again; the change is kept in the audit. Beyond the schema, 422
    unless from != to.
    """
    return transitions.remove_override(
        session=session, cache=cache, from_grasp=from_grasp, to_grasp=to_grasp,
        object_id=object, reason=reason, identity=identity)
