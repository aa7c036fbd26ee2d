"""Grasps, objects and expert transitions."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import Admin, CacheDep, SnapshotDep, WriteSessionDep
from app.api.schemas import (
    GraspPath,
    GraspPublic,
    ObjectPartPublic,
    ObjectPublic,
    TransitionOverrideCreate,
    TransitionOverridePublic,
    TransitionPublic,
)
from app.api.strict_json import StrictJsonRoute
from app.services import transitions

router = APIRouter(tags=["catalog"], route_class=StrictJsonRoute)


@router.get("/grasps", response_model=list[GraspPublic])
def list_grasps(snapshot: SnapshotDep) -> list[GraspPublic]:
    """The 33 grasp types of the Feix taxonomy."""
    return [GraspPublic.model_validate(g, from_attributes=True) for g in snapshot.catalog.grasps]


@router.get("/objects", response_model=list[ObjectPublic])
def list_objects(snapshot: SnapshotDep) -> list[ObjectPublic]:
    """The lab's objects, the grasps impossible for each and the grasps holding each part."""
    return [
        ObjectPublic(
            id=o.id,
            name=o.name,
            shape=o.shape,
            size=o.size,
            rationale=o.rationale,
            infeasible_grasps=sorted(o.infeasible_grasps),
            parts=[ObjectPartPublic(name=p.name, grasps=sorted(p.grasps)) for p in o.parts],
        )
        for o in snapshot.catalog.objects
    ]


@router.get("/transitions", response_model=list[TransitionPublic], response_model_by_alias=True)
def list_transitions(snapshot: SnapshotDep, object: str | None = None) -> list[TransitionPublic]:
    """Expert class, success probability p, override flag and deciding rule of every
    transition."""
    return [
        TransitionPublic.model_validate(t, from_attributes=True)
        for t in transitions.listing(snapshot, object_id=object)
    ]


@router.put(
    "/transitions/{from_grasp}/{to_grasp}",
    response_model=TransitionOverridePublic,
    response_model_by_alias=True,
)
def override_transition(
    from_grasp: GraspPath,
    to_grasp: GraspPath,
    body: TransitionOverrideCreate,
    session: WriteSessionDep,
    cache: CacheDep,
    identity: Admin,
) -> TransitionOverridePublic:
    """Set an expert override of one transition's class; the prior is rebuilt, counts stay."""
    row = transitions.set_override(
        session=session,
        cache=cache,
        from_grasp=from_grasp,
        to_grasp=to_grasp,
        transition_class=body.transition_class,
        object_id=body.object,
        reason=body.reason,
        identity=identity,
    )
    return TransitionOverridePublic.model_validate(row, from_attributes=True)
