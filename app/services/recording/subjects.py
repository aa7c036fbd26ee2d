"""The subjects a station records: the most recent first, for the Record page's picker."""

from __future__ import annotations

from datetime import datetime

from pydantic import BaseModel, Field
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.tables import DemonstrationRow

MAX_RECENT = 100


class RecentSubjectPublic(BaseModel):
    """A subject with their standing demonstrations and when they last recorded."""

    subject: str
    demonstrations: int
    last_at: datetime


class SubjectsPublic(BaseModel):
    """The recent subjects and how many recordings each should give in one session."""

    session_target: int = Field(description="the lab's target per subject and session "
                                            "(INHAND_SESSION_TARGET)")
    recent: list[RecentSubjectPublic]


def recent_subjects(session: Session, *, session_target: int, limit: int = 10) -> SubjectsPublic:
    """Given the target, return the `limit` subjects who recorded last, most recent first.

    Retracted recordings count as recorded then, not as demonstrations.
    """
    standing = func.count().filter(DemonstrationRow.retracted_at.is_(None))
    last = func.max(DemonstrationRow.created_at)
    rows = session.execute(select(DemonstrationRow.subject, standing, last)
                           .group_by(DemonstrationRow.subject)
                           .order_by(last.desc(), DemonstrationRow.subject).limit(limit))
    return SubjectsPublic(session_target=session_target, recent=[
        RecentSubjectPublic(subject=subject, demonstrations=int(count), last_at=at)
        for subject, count, at in rows])
