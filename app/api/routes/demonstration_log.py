"""The demonstration log as a CSV or JSON download (mounted before /demonstrations/{id})."""

from __future__ import annotations

from datetime import UTC, datetime

from fastapi import APIRouter, Response

from app.api.deps import DemonstrationFilterDep, ReadSessionDep, TokenHolder
from app.services.recording import demonstration_log
from app.services.recording.demonstrations import DemonstrationFilter

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"])

FORMATS = {"csv": (demonstration_log.export_csv, "text/csv"),
           "json": (demonstration_log.export_json, "application/json")}


def _download(session: ReadSessionDep, fmt: str,
              filters: DemonstrationFilter) -> Response:
    """The matching demonstrations in a format, as an attachment named after the moment."""
    write, media_type = FORMATS[fmt]
    body = write(demonstration_log.matching(session, filters))
    filename = f"inhand-demonstrations-{datetime.now(UTC):%Y%m%d-%H%M%S}.{fmt}"
    return Response(body, media_type=media_type,
                    headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.get("/export.csv", response_class=Response,
            responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}})
def export_demonstrations(
    session: ReadSessionDep, _reader: TokenHolder, filters: DemonstrationFilterDep
) -> Response:
    """The demonstrations matching the filters as CSV, oldest first (for `inhand demo import`)."""
    return _download(session, "csv", filters)


@router.get("/export.json", response_class=Response, responses={200: {"content": {
    "application/json": {"schema": {"type": "array", "items": {
        "$ref": "#/components/schemas/DemonstrationPublic"}}}}}})
def export_demonstrations_json(
    session: ReadSessionDep, _reader: TokenHolder, filters: DemonstrationFilterDep
) -> Response:
    """The demonstrations matching the filters as a JSON download, oldest first.

    The records are those GET /demonstrations lists.
    """
    return _download(session, "json", filters)
