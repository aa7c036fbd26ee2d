"""The robot's experience (paper V).

Record and list its attempts at transitions, and what they taught about each p_ijm.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends

from app.api.deps import (
    CacheDep,
    Executor,
    KnownObjectFilter,
    ReadSessionDep,
    SnapshotDep,
    TokenHolder,
    WriteSessionDep,
    require_reader,
)
from app.api.schemas import ExecutionCreate, ObjectFilter, Offset, PageSize
from app.api.strict_json import StrictJsonRoute
from app.services.recording import robot
from app.services.recording.robot import ExecutionPage, ExecutionPublic, TransitionEstimatePublic

router = APIRouter(tags=["robot"], route_class=StrictJsonRoute)


@router.post("/executions", response_model=ExecutionPublic, status_code=201)
def record_execution(
    identity: Executor, body: ExecutionCreate, session: WriteSessionDep, cache: CacheDep
) -> ExecutionPublic:
    """Store one attempt of the robot at from -> to with an object; `policy=robot` learns p from it.

    Takes a robot, operator or admin token. A 201 means it is committed. Beyond the schema, 422
    unless from != to.
    """
    return robot.record(session=session, cache=cache, object_id=body.object,
                        start=body.from_grasp, end=body.to_grasp, success=body.success,
                        notes=body.notes, identity=identity)


@router.get("/executions", response_model=ExecutionPage)
def list_executions(
    session: ReadSessionDep,
    _reader: TokenHolder,
    object: KnownObjectFilter,
    offset: Offset = 0,
    limit: PageSize = 50,
) -> ExecutionPage:
    """Executions, newest first, of one object if given."""
    return robot.list_page(session, object_id=object, offset=offset, limit=limit)


@router.get("/robot/estimates", response_model=list[TransitionEstimatePublic],
            dependencies=[Depends(require_reader)])
def robot_estimates(
    snapshot: SnapshotDep, object: ObjectFilter = None,
) -> list[TransitionEstimatePublic]:
    """Per transition the robot has tried.

    Successes, failures, the expert's p and the Beta posterior of p_ijm that `policy=robot`
    plans with.
    """
    return robot.estimates(snapshot, object_id=object)
