"""Skipped queries and why, stored beside the demonstrations and listed and exported like them.

When several subjects could not do a query, their skips are evidence that the transition is hard.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Literal, get_args

from pydantic import BaseModel
from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session

from app.db.tables import QuerySkipRow
from app.errors import InvalidInput
from app.services.auth import Identity, log_write
from app.services.csv_cells import csv_bytes
from app.services.lab.catalog import Catalog
from app.services.limits import MAX_NAME_LENGTH, MAX_PAGE_SIZE, MAX_TEXT_LENGTH, clean_text
from app.services.public import Page

SkipReason = Literal["could_not_do_it", "dropped_object", "other"]
SKIP_REASONS: tuple[str, ...] = get_args(SkipReason)
#: The reason that says the subject tried and failed: evidence that the transition is hard.
COULD_NOT_DO_IT: SkipReason = "could_not_do_it"
#: "Several subjects": from this many different subjects a query's "could not do it" skips are
#: shown on Progress as evidence that the transition is hard.
HARD_EVIDENCE_SUBJECTS = 2
CSV_HEADER = ("id", "created_at", "object", "start", "goal", "subject", "reason", "notes",
              "operator")


class SkipPublic(BaseModel):
    """One skipped query: which, for which subject, why, by whom and when."""

    id: int
    object: str
    start: int
    goal: int
    subject: str
    reason: SkipReason
    notes: str
    operator: str
    created_at: datetime

    @classmethod
    def from_row(cls, row: QuerySkipRow) -> SkipPublic:
        """The public form of a stored skip."""
        return cls(id=row.id, object=row.object_id, start=row.start, goal=row.goal,
                   subject=row.subject, reason=row.reason, notes=row.notes,  # type: ignore[arg-type]
                   operator=row.operator, created_at=row.created_at)


class SkipPage(Page[SkipPublic]):
    """A page of skips, newest first, and how many match in all."""


class HardQueryPublic(BaseModel):
    """A query that several subjects could not do: how many subjects, how many skips, the last."""

    object: str
    start: int
    goal: int
    subjects: int
    skips: int
    last_at: datetime


def record(
    *, session: Session, catalog: Catalog, object_id: str, start: int, goal: int, subject: str,
    reason: str, notes: str = "", identity: Identity | None = None,
) -> SkipPublic:
    """Store why a query was skipped.

    "could not do it" and "dropped the object" happen to a subject, so they need one; "other"
    needs notes saying what. A lease on the query stays: the station gives it back as it moves
    on (so its next claim is another query).
    """
    catalog.index_of_object(object_id, ("body", "object"))
    catalog.index_of_grasp(start, ("body", "start"))
    catalog.index_of_grasp(goal, ("body", "goal"))
    if start == goal:
        raise InvalidInput("start and goal must differ: a query moves the hand", ("body", "goal"))
    if reason not in SKIP_REASONS:
        raise InvalidInput(f"unknown reason {reason!r}; allowed: {', '.join(SKIP_REASONS)}",
                           ("body", "reason"))
    subject = clean_text(subject, "subject", limit=MAX_NAME_LENGTH,
                         required=reason != "other")
    notes = clean_text(notes, "notes", limit=MAX_TEXT_LENGTH)
    if reason == "other" and not notes:
        raise InvalidInput("say why in notes when the reason is other", ("body", "notes"))
    row = QuerySkipRow(object_id=object_id, start=start, goal=goal, subject=subject,
                       reason=reason, notes=notes, operator=identity.name if identity else "",
                       created_at=datetime.now(UTC),
                       token_id=identity.token_id if identity else None)
    session.add(row)
    log_write(session, identity, "query.skip", f"{object_id} {start}->{goal} {reason}")
    session.flush()
    return SkipPublic.from_row(row)


def _utc(moment: datetime) -> datetime:
    """An aware UTC datetime (naive ones are taken as UTC), as the table stores them."""
    return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)


def _filtered(
    object_id: str | None, subject_prefix: str | None, reason: str | None,
    created_from: datetime | None = None, created_before: datetime | None = None,
) -> Select[tuple[QuerySkipRow]]:
    """The skips matching the filters, created in [created_from, created_before) when given.

    An unknown reason is a 422 naming it.
    """
    if reason is not None and reason not in SKIP_REASONS:
        raise InvalidInput(f"unknown reason {reason!r}; allowed: {', '.join(SKIP_REASONS)}",
                           ("query", "reason"))
    query = select(QuerySkipRow)
    if object_id is not None:
        query = query.where(QuerySkipRow.object_id == object_id)
    if subject_prefix:
        query = query.where(QuerySkipRow.subject.istartswith(subject_prefix, autoescape=True))
    if reason is not None:
        query = query.where(QuerySkipRow.reason == reason)
    if created_from is not None:
        query = query.where(QuerySkipRow.created_at >= _utc(created_from))
    if created_before is not None:
        query = query.where(QuerySkipRow.created_at < _utc(created_before))
    return query


def list_page(
    session: Session, *, object_id: str | None = None, subject_prefix: str | None = None,
    reason: str | None = None, offset: int = 0, limit: int = 50,
    created_from: datetime | None = None, created_before: datetime | None = None,
) -> SkipPage:
    """A page of skips, newest first (filters as the demonstration log's)."""
    query = _filtered(object_id, subject_prefix, reason, created_from, created_before)
    total = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    rows = session.scalars(query.order_by(QuerySkipRow.id.desc()).offset(offset).limit(limit))
    return SkipPage(items=[SkipPublic.from_row(r) for r in rows], total=int(total),
                    offset=offset, limit=limit)


def export_csv(
    session: Session, *, object_id: str | None = None, subject_prefix: str | None = None,
    reason: str | None = None, created_from: datetime | None = None,
    created_before: datetime | None = None,
) -> bytes:
    """The skips matching the filters as CSV (UTF-8, header CSV_HEADER), oldest first."""
    query = _filtered(object_id, subject_prefix, reason, created_from,
                      created_before).order_by(QuerySkipRow.id)
    return csv_bytes(CSV_HEADER, (
        (row.id, row.created_at.isoformat(), row.object_id, row.start, row.goal, row.subject,
         row.reason, row.notes, row.operator)
        for row in session.scalars(query.execution_options(yield_per=MAX_PAGE_SIZE))))


def hard_queries(
    session: Session, *, object_id: str | None = None,
    min_subjects: int = HARD_EVIDENCE_SUBJECTS,
) -> list[HardQueryPublic]:
    """The queries at least `min_subjects` subjects could not do, most subjects first.

    Evidence that the transition is hard for a human, and a candidate expert override.
    """
    if min_subjects < 1:
        raise InvalidInput("min_subjects must be at least 1", ("query", "min_subjects"))
    subjects = func.count(QuerySkipRow.subject.distinct())
    query = (select(QuerySkipRow.object_id, QuerySkipRow.start, QuerySkipRow.goal, subjects,
                    func.count(), func.max(QuerySkipRow.created_at))
             .where(QuerySkipRow.reason == COULD_NOT_DO_IT)
             .group_by(QuerySkipRow.object_id, QuerySkipRow.start, QuerySkipRow.goal)
             .having(subjects >= min_subjects))
    if object_id is not None:
        query = query.where(QuerySkipRow.object_id == object_id)
    found = [HardQueryPublic(object=o, start=s, goal=g, subjects=int(n), skips=int(k),
                             last_at=last)
             for o, s, g, n, k, last in session.execute(query)]
    return sorted(found, key=lambda h: (-h.subjects, -h.skips, h.object, h.start, h.goal))

