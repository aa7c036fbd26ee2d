"""The demonstration log: record, list, read and retract."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Header, Response
from pydantic import BaseModel

from app.api.contract import error_responses, link
from app.api.deps import (
    CacheDep,
    DemonstrationFilterDep,
    Operator,
    OperatorWrite,
    ReadSessionDep,
    TokenHolder,
    WriteSessionDep,
)
from app.api.schemas import (
    DemonstrationBatchCreate,
    DemonstrationCreate,
    IdempotencyKey,
    Offset,
    PageSize,
    RecordId,
)
from app.api.strict_json import StrictJsonRoute
from app.services.recording import demonstrations
from app.services.recording.demonstrations import (
    DemonstrationBatchRecorded,
    DemonstrationPage,
    DemonstrationPublic,
    DemonstrationRecorded,
    Recording,
)

#: The Idempotency-Key of a write (one demonstration or one batch).
IdempotencyHeader = Annotated[IdempotencyKey | None, Header(
    description="Any unique string per submission: a retry with the same key returns the first "
                "answer and stores nothing twice")]

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"], route_class=StrictJsonRoute)


def _created(answer: BaseModel, replayed: bool) -> Response:
    """The 201 of a write as JSON encoded straight from the service's answer.

    Already of the documented response model, so FastAPI's second validation and encoding are
    skipped.
    """
    return Response(answer.model_dump_json(), status_code=201, media_type="application/json",
                    headers={"Idempotent-Replay": "true"} if replayed else None)


def _recording(body: DemonstrationCreate) -> Recording:
    """The service's form of one submitted demonstration."""
    return Recording(body.object, body.sequence, body.subject, body.notes, body.operator,
                     body.stream_id)


@router.post("", response_model=DemonstrationRecorded, status_code=201, responses={
    201: {"description": "Recorded and committed", "links": {
        "GetDemonstration": link("get_demonstration", demonstration_id="/id"),
        "RetractDemonstration": link("retract_demonstration", demonstration_id="/id")}},
    **error_responses(409)})
async def record_demonstration(
    transaction: OperatorWrite, body: DemonstrationCreate, cache: CacheDep,
    idempotency_key: IdempotencyHeader = None,
) -> Response:
    """Store an observed sequence; every transition updates its parent set's counts.

    A 201 means the demonstration and its counts are committed. Beyond the schema, 422 unless
    the sequence, its consecutive repeats collapsed, has 2 to horizon + 1 grasps, a start other
    than its goal and the goal only at its end.
    """
    recorded, replayed = await transaction.run(
        lambda session, identity: demonstrations.record_once(
            session=session, cache=cache, idempotency_key=idempotency_key,
            recording=_recording(body), identity=identity))
    return _created(recorded, replayed)


@router.post("/batch", response_model=DemonstrationBatchRecorded, status_code=201,
             responses=error_responses(409))
async def record_batch(
    transaction: OperatorWrite, body: DemonstrationBatchCreate, cache: CacheDep,
    idempotency_key: IdempotencyHeader = None,
) -> Response:
    """Store up to 1000 demonstrations in one transaction, all or none.

    A bad one is named by its index in `recordings`. A 201 means every one and its counts are
    committed. Beyond the schema, each recording is refused as in POST /demonstrations.
    """
    recordings = [_recording(r) for r in body.recordings]
    recorded, replayed = await transaction.run(
        lambda session, identity: demonstrations.record_batch_once(
            session=session, cache=cache, idempotency_key=idempotency_key, identity=identity,
            recordings=recordings))
    return _created(recorded, replayed)


@router.get("", response_model=DemonstrationPage)
def list_demonstrations(
    session: ReadSessionDep,
    _reader: TokenHolder,
    filters: DemonstrationFilterDep,
    offset: Offset = 0,
    limit: PageSize = 50,
) -> DemonstrationPage:
    """Demonstrations, newest first, filtered by object, subject and creation time.

    The subject matches exactly, or `subject_prefix` its start in any case.
    """
    return demonstrations.list_page(session, filters, offset=offset, limit=limit)


@router.get("/{demonstration_id}", response_model=DemonstrationPublic,
            responses=error_responses(404))
def get_demonstration(
    demonstration_id: RecordId, session: ReadSessionDep, _reader: TokenHolder
) -> DemonstrationPublic:
    """One demonstration."""
    return demonstrations.get(session, demonstration_id)


@router.delete("/{demonstration_id}", response_model=DemonstrationPublic,
               responses=error_responses(404, 409))
def retract_demonstration(
    identity: Operator, demonstration_id: RecordId, session: WriteSessionDep, cache: CacheDep
) -> DemonstrationPublic:
    """Retract: subtract exactly what it added; the record stays, marked."""
    return demonstrations.retract(session=session, cache=cache,
                                  demonstration_id=demonstration_id, identity=identity)
