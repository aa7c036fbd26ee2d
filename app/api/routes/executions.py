"""The robot's executions: record and list attempts at transitions (paper V)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import CacheDep, Executor, ReadSessionDep, TokenHolder, WriteSessionDep
from app.api.schemas import ExecutionCreate, ExecutionPage, ExecutionPublic, Offset
from app.db.tables import ExecutionRow
from app.services import robot

router = APIRouter(prefix="/executions", tags=["robot"])


def _public(row: ExecutionRow) -> ExecutionPublic:
    return ExecutionPublic(id=row.id, object=row.object_id, from_grasp=row.from_grasp,
                           to_grasp=row.to_grasp, success=row.success, notes=row.notes,
                           created_at=row.created_at)


@router.post("", response_model=ExecutionPublic, status_code=201)
def record(
    body: ExecutionCreate, session: WriteSessionDep, cache: CacheDep, identity: Executor
) -> ExecutionPublic:
    """Store one attempt of the robot at from -> to with an object (robot, operator or admin
    token); `policy=robot` learns p from it. A 201 means it is committed."""
    return _public(robot.record(session=session, cache=cache, object_id=body.object,
                                start=body.from_grasp, end=body.to_grasp, success=body.success,
                                notes=body.notes, identity=identity))


@router.get("", response_model=ExecutionPage)
def list_executions(
    session: ReadSessionDep,
    _reader: TokenHolder,
    object: Annotated[str | None, Query(max_length=64)] = None,
    offset: Offset = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
) -> ExecutionPage:
    """Executions, newest first, of one object if given."""
    rows, total = robot.list_page(session, object_id=object, offset=offset, limit=limit)
    return ExecutionPage(items=[_public(r) for r in rows], total=total, offset=offset,
                         limit=limit)
