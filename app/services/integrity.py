"""Checking that the stored counts equal a recount of the demonstration log."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.tables import CountRow, DemonstrationRow
from app.model.learning import collapse_holds
from app.services.demonstrations import parse_sequence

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


def recount(session: Session) -> Counter[CountKey]:
    """N[object, state, goal, action] recounted from every non-retracted demonstration."""
    counts: Counter[CountKey] = Counter()
    rows = session.execute(select(DemonstrationRow.object_id, DemonstrationRow.sequence)
                           .where(DemonstrationRow.retracted_at.is_(None)))
    for object_id, sequence in rows:
        grasps = collapse_holds(parse_sequence(sequence))
        for state, action in zip(grasps, grasps[1:]):
            counts[(object_id, state, grasps[-1], action)] += 1
    return counts


def stored_counts(session: Session) -> Counter[CountKey]:
    """The counts table, zeros left out."""
    rows = session.scalars(select(CountRow).where(CountRow.count != 0))
    return Counter({(r.object_id, r.state, r.goal, r.action): r.count for r in rows})


def count_differences(session: Session) -> list[CountDifference]:
    """Every cell where the counts table and the recount of the log disagree."""
    stored, recounted = stored_counts(session), recount(session)
    return [CountDifference(*key, stored=stored[key], recounted=recounted[key])
            for key in sorted(set(stored) | set(recounted)) if stored[key] != recounted[key]]
