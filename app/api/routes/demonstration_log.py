"""The demonstration log as a CSV download (mounted before /demonstrations/{id})."""

from __future__ import annotations

from datetime import UTC, datetime

from fastapi import APIRouter, Response

from app.api.deps import KnownObjectFilter, ReadSessionDep, TokenHolder
from app.api.schemas import Moment, QueryBool, SubjectFilter, SubjectPrefixFilter
from app.services import demonstration_log

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"])


@router.get("/export.csv", response_class=Response,
            responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}})
def export_demonstrations(
    session: ReadSessionDep,
    _reader: TokenHolder,
    object: KnownObjectFilter,
    subject: SubjectFilter = None,
    subject_prefix: SubjectPrefixFilter = None,
    include_retracted: QueryBool = True,
    created_from: Moment | None = None,
    created_before: Moment | None = None,
) -> Response:
    """The demonstrations matching the filters as CSV, oldest first (readable by
    `inhand demo import`)."""
    body = demonstration_log.export_csv(
        session, object_id=object, subject=subject, include_retracted=include_retracted,
        created_from=created_from, created_before=created_before, subject_prefix=subject_prefix)
    filename = f"inhand-demonstrations-{datetime.now(UTC):%Y%m%d-%H%M%S}.csv"
    return Response(body, media_type="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="{filename}"'})
