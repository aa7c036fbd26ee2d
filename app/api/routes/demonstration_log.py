"""The demonstration log as a CSV or JSON download (mounted before /demonstrations/{id})."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Response

from app.api.deps import KnownObjectFilter, ReadSessionDep, TokenHolder
from app.api.schemas import Moment, QueryBool, SubjectFilter, SubjectPrefixFilter
from app.services import demonstration_log

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"])

FORMATS = {"csv": (demonstration_log.export_csv, "text/csv"),
           "json": (demonstration_log.export_json, "application/json")}


def log_filters(
    object: KnownObjectFilter,
    subject: SubjectFilter = None,
    subject_prefix: SubjectPrefixFilter = None,
    include_retracted: QueryBool = True,
    created_from: Moment | None = None,
    created_before: Moment | None = None,
) -> dict[str, Any]:
    """The Data page's filters of the log, as demonstration_log.matching takes them."""
    return {"object_id": object, "subject": subject, "subject_prefix": subject_prefix,
            "include_retracted": include_retracted, "created_from": created_from,
            "created_before": created_before}


LogFilters = Annotated[dict[str, Any], Depends(log_filters)]


def _download(session: ReadSessionDep, fmt: str, filters: dict[str, Any]) -> Response:
    """The matching demonstrations in a format, as an attachment named after the moment."""
    write, media_type = FORMATS[fmt]
    body = write(demonstration_log.matching(session, **filters))
    filename = f"inhand-demonstrations-{datetime.now(UTC):%Y%m%d-%H%M%S}.{fmt}"
    return Response(body, media_type=media_type,
                    headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/export.csv", response_class=Response,
            responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}})
def export_demonstrations(
    session: ReadSessionDep, _reader: TokenHolder, filters: LogFilters,
) -> Response:
    """The demonstrations matching the filters as CSV, oldest first (readable by
    `inhand demo import`)."""
    return _download(session, "csv", filters)


@router.get("/export.json", response_class=Response, responses={200: {"content": {
    "application/json": {"schema": {"type": "array", "items": {
        "$ref": "#/components/schemas/DemonstrationPublic"}}}}}})
def export_demonstrations_json(
    session: ReadSessionDep, _reader: TokenHolder, filters: LogFilters,
) -> Response:
    """The demonstrations matching the filters as a JSON download, oldest first (the records
    GET /demonstrations lists)."""
    return _download(session, "json", filters)

