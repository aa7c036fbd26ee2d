"""Grasps, objects and expert transitions."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import Admin, CacheDep, SnapshotDep, WriteSessionDep
from app.api.schemas import GraspPath, ObjectFilter, TransitionOverrideCreate
from app.api.strict_json import StrictJsonRoute
from app.model.taxonomy import Grasp
from app.services import transitions
from app.services.catalog import ObjectPublic
from app.services.transitions import TransitionOverridePublic, TransitionPublic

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
    """Expert class, success probability p, override flag and deciding rule of every
    transition."""
    return transitions.list_transitions(snapshot, object_id=object)


@router.put("/transitions/{from_grasp}/{to_grasp}", response_model=TransitionOverridePublic)
def override_transition(
    identity: Admin,
    from_grasp: GraspPath,
    to_grasp: GraspPath,
    body: TransitionOverrideCreate,
    session: WriteSessionDep,
    cache: CacheDep,
) -> TransitionOverridePublic:
    """Set an expert override of one transition's class; the prior is rebuilt, counts stay."""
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
