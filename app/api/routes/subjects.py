"""The subjects to pick from on the Record page (they name people: a token)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import ReadSessionDep, SettingsDep, TokenHolder
from app.services.recording import subjects
from app.services.recording.subjects import SubjectsPublic

router = APIRouter(tags=["demonstrations"])


@router.get("/subjects", response_model=SubjectsPublic)
def recent_subjects(
    session: ReadSessionDep, settings: SettingsDep, _reader: TokenHolder,
    limit: Annotated[int, Query(ge=1, le=subjects.MAX_RECENT)] = 10,
) -> SubjectsPublic:
    """The subjects who recorded last, most recent first, and the recordings target per session."""
    return subjects.recent_subjects(session, session_target=settings.session_target, limit=limit)
