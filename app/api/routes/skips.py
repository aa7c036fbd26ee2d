"""Skipped queries: record why, list and export them, and those several subjects could not do.

Recording is an operator's write; listing and export name subjects, so they need a token; the
queries several subjects could not do are open like Progress.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated

from fastapi import APIRouter, Depends, Query, Response

from app.api.deps import (
    CacheDep,
    KnownObjectFilter,
    Operator,
    ReadSessionDep,
    TokenHolder,
    WriteSessionDep,
    require_reader,
)
from app.api.schemas import (
    Moment,
    Offset,
    PageSize,
    SkipCreate,
    SubjectPrefixFilter,
)
from app.api.strict_json import StrictJsonRoute
from app.services.recording import skips
from app.services.recording.skips import HardQueryPublic, SkipPage, SkipPublic, SkipReason

router = APIRouter(prefix="/queries", tags=["active learning"], route_class=StrictJsonRoute)

ReasonFilter = Annotated[SkipReason | None, Query(description="only skips with this reason")]
CreatedFrom = Annotated[Moment | None, Query(
    description="only those created at or after this time (ISO 8601; naive = UTC)")]
CreatedBefore = Annotated[Moment | None, Query(
    description="only those created before this time (ISO 8601; naive = UTC)")]


@router.post("/skips", response_model=SkipPublic, status_code=201)
def skip_query(
    identity: Operator, body: SkipCreate, session: WriteSessionDep, cache: CacheDep,
) -> SkipPublic:
    """Store why a query was not recorded for a subject.

    Its lease, if any, stays until the station gives it back. Beyond the schema, 422 unless
    start != goal.
    """
    return skips.record(session=session, catalog=cache.current().catalog, object_id=body.object,
                        start=body.start, goal=body.goal, subject=body.subject,
                        reason=body.reason, notes=body.notes, identity=identity)


@router.get("/skips", response_model=SkipPage)
def list_skips(
    session: ReadSessionDep, _reader: TokenHolder, object: KnownObjectFilter,
    subject_prefix: SubjectPrefixFilter = None, reason: ReasonFilter = None,
    offset: Offset = 0, limit: PageSize = 50, created_from: CreatedFrom = None,
    created_before: CreatedBefore = None,
) -> SkipPage:
    """Skipped queries, newest first, by object, subject (its start, any case) and reason."""
    return skips.list_page(session, object_id=object, subject_prefix=subject_prefix,
                           reason=reason, offset=offset, limit=limit,
                           created_from=created_from, created_before=created_before)


@router.get("/skips/export.csv", response_class=Response,
            responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}})
def export_skips(
    session: ReadSessionDep, _reader: TokenHolder, object: KnownObjectFilter,
    subject_prefix: SubjectPrefixFilter = None, reason: ReasonFilter = None,
    created_from: CreatedFrom = None, created_before: CreatedBefore = None,
) -> Response:
    """The skips matching the filters as CSV, oldest first."""
    body = skips.export_csv(session, object_id=object, subject_prefix=subject_prefix,
                            reason=reason, created_from=created_from,
                            created_before=created_before)
    filename = f"inhand-skips-{datetime.now(UTC):%Y%m%d-%H%M%S}.csv"
    return Response(body, media_type="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/hard", response_model=list[HardQueryPublic], dependencies=[Depends(require_reader)])
def hard_queries(
    session: ReadSessionDep, object: KnownObjectFilter,
    min_subjects: Annotated[int, Query(ge=1, le=1000, description=(
        "shown from this many different subjects"))] = skips.HARD_EVIDENCE_SUBJECTS,
) -> list[HardQueryPublic]:
    """Queries that several subjects could not do (skips "could_not_do_it"), most subjects first.

    Evidence that the transition is hard.
    """
    return skips.hard_queries(session, object_id=object, min_subjects=min_subjects)
