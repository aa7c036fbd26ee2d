"""The demonstration log as a CSV download (mounted before /demonstrations/{id})."""

from __future__ import annotations

from datetime import UTC, datetime

from fastapi import APIRouter, Response

from app.api.deps import DemonstrationFilterDep, ReadSessionDep, TokenHolder
from app.services.recording import demonstration_log

router = APIRouter(prefix="/demonstrations", tags=["demonstrations"])


@router.get("/export.csv", response_class=Response,
            responses={200: {"content": {"text/csv": {"schema": {"type": "string"}}}}})
def export_demonstrations(
    session: ReadSessionDep, _reader: TokenHolder, filters: DemonstrationFilterDep
) -> Response:
    """The demonstrations matching the filters as CSV, oldest first (for `inhand demo import`)."""
    body = demonstration_log.export_csv(session, filters)
    filename = f"inhand-demonstrations-{datetime.now(UTC):%Y%m%d-%H%M%S}.csv"
    return Response(body, media_type="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="{filename}"'})
