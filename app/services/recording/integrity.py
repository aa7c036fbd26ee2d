"""Checking that the stored counts equal a recount of the demonstration log."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.tables import CountRow, DemonstrationRow
from app.model.learning import collapse_holds
from app.services.recording.demonstrations import parse_sequence

CountKey = tuple[str, int, int, int]


@dataclass(frozen=True, slots=True)
class CountDifference:
    """A parent-set action whose stored count differs from the recount of the log."""

    object: str
    state: int
    goal: int
    action: int
    stored: int
    recounted: int


def standing_observations(
    session: Session, object_id: str | None = None
) -> Iterator[tuple[str, CountKey]]:
    """Every observation of the standing demonstrations: (subject, (object, state, goal, action)).

    Of one object if given; in grasp ids.
    """
    query = (select(DemonstrationRow.object_id, DemonstrationRow.subject,
                    DemonstrationRow.sequence)
             .where(DemonstrationRow.retracted_at.is_(None)))
    if object_id is not None:
        query = query.where(DemonstrationRow.object_id == object_id)
    for demonstrated, subject, sequence in session.execute(query).all():
        grasps = collapse_holds(parse_sequence(sequence))
        for state, action in zip(grasps, grasps[1:]):
            yield subject, (demonstrated, state, grasps[-1], action)


def recount(session: Session) -> Counter[CountKey]:
    """N[object, state, goal, action] recounted from every non-retracted demonstration."""
    return Counter(key for _, key in standing_observations(session))


def stored_counts(session: Session) -> Counter[CountKey]:
    """The counts table, zeros left out."""
    rows = session.scalars(select(CountRow).where(CountRow.count != 0))
    return Counter({(r.object_id, r.state, r.goal, r.action): r.count for r in rows})


def count_differences(session: Session) -> list[CountDifference]:
    """Every cell where the counts table and the recount of the log disagree."""
    stored, recounted = stored_counts(session), recount(session)
    return [CountDifference(*key, stored=stored[key], recounted=recounted[key])
            for key in sorted(set(stored) | set(recounted)) if stored[key] != recounted[key]]
