"""The demonstration log: record, list, read and retract."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import APIRouter, Header, Query, Response

from app.api.deps import CacheDep, Operator, ReadSessionDep, TokenHolder, WriteSessionDep
from app.api.schemas import (
    DemonstrationCreate,
    DemonstrationPage,
    DemonstrationPublic,
    DemonstrationRecorded,
    Offset,
    RecordId,
)
from app.api.strict_json import StrictJsonRoute
from app.db.tables import DemonstrationRow
from app.services import demonstrations

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"], route_class=StrictJsonRoute)


def _public(row: DemonstrationRow) -> DemonstrationPublic:
    return DemonstrationPublic(
        id=row.id, object=row.object_id, sequence=demonstrations.parse_sequence(row.sequence),
        start=row.start, goal=row.goal, subject=row.subject, operator=row.operator,
        notes=row.notes, created_at=row.created_at, retracted_at=row.retracted_at,
        stream_id=row.stream_id)


@router.post("", response_model=DemonstrationRecorded, status_code=201)
def record(
    body: DemonstrationCreate, session: WriteSessionDep, cache: CacheDep, identity: Operator,
    response: Response,
    idempotency_key: Annotated[str | None, Header(
        description="Any unique string per submission: a retry with the same key returns the "
                    "first answer and stores nothing twice")] = None,
) -> DemonstrationRecorded:
    """Store an observed sequence; every transition updates its parent set's counts. A 201
    means the demonstration and its counts are committed."""
    result, replayed = demonstrations.record_once(
        session=session, cache=cache, idempotency_key=idempotency_key, object_id=body.object,
        sequence=body.sequence, subject=body.subject, notes=body.notes, operator=body.operator,
        stream_id=body.stream_id, identity=identity)
    if replayed:
        response.headers["Idempotent-Replay"] = "true"
    return DemonstrationRecorded.model_validate(result)


@router.get("", response_model=DemonstrationPage)
def list_demonstrations(
    session: ReadSessionDep,
    _reader: TokenHolder,
    object: Annotated[str | None, Query(max_length=64)] = None,
    subject: Annotated[str | None, Query(max_length=1000)] = None,
    subject_prefix: Annotated[str | None, Query(
        max_length=1000, description="only subjects starting with this text, in any case")] = None,
    include_retracted: bool = True,
    offset: Offset = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
    created_from: Annotated[datetime | None, Query(
        description="only those created at or after this time (ISO 8601; naive = UTC)")] = None,
    created_before: Annotated[datetime | None, Query(
        description="only those created before this time (ISO 8601; naive = UTC)")] = None,
) -> DemonstrationPage:
    """Demonstrations, newest first, filtered by object, subject (exact, or its start in any
    case) and creation time."""
    rows, total = demonstrations.list_page(
        session, object_id=object, subject=subject, include_retracted=include_retracted,
        offset=offset, limit=limit, created_from=created_from, created_before=created_before,
        subject_prefix=subject_prefix)
    return DemonstrationPage(items=[_public(r) for r in rows], total=total, offset=offset,
                             limit=limit)


@router.get("/{demonstration_id}", response_model=DemonstrationPublic)
def get_demonstration(
    demonstration_id: RecordId, session: ReadSessionDep, _reader: TokenHolder
) -> DemonstrationPublic:
    """One demonstration."""
    return _public(demonstrations.get(session, demonstration_id))


@router.delete("/{demonstration_id}", response_model=DemonstrationPublic)
def retract(
    demonstration_id: RecordId, session: WriteSessionDep, cache: CacheDep, identity: Operator
) -> DemonstrationPublic:
    """Retract: subtract exactly what it added; the record stays, marked retracted."""
    return _public(demonstrations.retract(session=session, cache=cache,
                                          demonstration_id=demonstration_id, identity=identity))
