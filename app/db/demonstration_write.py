"""One demonstration's write (POST /demonstrations) on the DB-API connection, in a few calls.

A demonstration bumps the revision, inserts its log row, adds its counts (eq. 17), releases the
claim on its query and logs the write, all in the session's one transaction. Built and run
through SQLAlchemy each of those statements costs ten times what the driver does with it, so
here they are fixed SQL sent on the session's own DB-API connection (the drivers keep them
prepared):

- SQLite: five statements, each a few microseconds inside the database;
- PostgreSQL: two round trips: the revision bump, which takes the writers' row lock first (as
  every model-changing write does, so concurrent writers of several processes queue on it and
  never deadlock on count rows), then one data-modifying CTE doing the rest.

Batches (`db.repository`) keep SQLAlchemy's multi-row statements: their cost is per batch.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import datetime
from functools import lru_cache
from typing import Any

from sqlalchemy import Dialect
from sqlalchemy.orm import Session

from app.db.tables import DemonstrationRow

_BUMP_REVISION = (
    "UPDATE hyperparameters SET revision = revision + 1 WHERE id = 1 RETURNING revision")
_INSERT_DEMONSTRATION = (
    "INSERT INTO demonstrations (object_id, sequence, start, goal, subject, operator, notes, "
    "created_at, token_id, stream_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
_ADD_COUNT = (
    "INSERT INTO counts (object_id, state, goal, action, count) VALUES (?, ?, ?, ?, ?) "
    "ON CONFLICT (object_id, state, goal, action) DO UPDATE SET count = count + excluded.count")
_RELEASE_CLAIM = "DELETE FROM query_claims WHERE object_id = ? AND state = ? AND goal = ?"
_LOG_WRITE = "INSERT INTO write_log (created_at, token_id, action, target) VALUES (?, ?, ?, ?)"

#: PostgreSQL: everything but the revision bump in one round trip; the counts arrive as four
#: arrays (state, goal, action, n), one element per parent set the demonstration updated.
_POSTGRES_REST = """
WITH demonstration AS (
    INSERT INTO demonstrations (object_id, sequence, start, goal, subject, operator, notes,
                                created_at, token_id, stream_id)
    VALUES (%(object_id)s, %(sequence)s, %(start)s, %(goal)s, %(subject)s, %(operator)s,
            %(notes)s, %(created_at)s, %(token_id)s, %(stream_id)s)
    RETURNING id
), counted AS (
    INSERT INTO counts (object_id, state, goal, action, count)
    SELECT %(object_id)s, s, g, a, n
    FROM unnest(%(states)s::integer[], %(goals)s::integer[], %(actions)s::integer[],
                %(counts)s::integer[]) AS added(s, g, a, n)
    ON CONFLICT (object_id, state, goal, action)
    DO UPDATE SET count = counts.count + excluded.count
), released AS (
    DELETE FROM query_claims
    WHERE object_id = %(object_id)s AND state = %(start)s AND goal = %(goal)s
), logged AS (
    INSERT INTO write_log (created_at, token_id, action, target)
    VALUES (%(created_at)s, %(token_id)s, %(action)s, %(target)s)
)
SELECT id FROM demonstration
"""


@dataclass(frozen=True, slots=True)
class DemonstrationWrite:
    """What one demonstration stores: its log row, its counts and its write-log row."""

    object_id: str
    sequence: str
    start: int
    goal: int
    subject: str
    operator: str
    notes: str
    created_at: datetime
    token_id: int | None
    stream_id: str | None
    #: n added to N[object, state, goal, action] for each (state, goal, action), n > 0.
    counts: Mapping[tuple[int, int, int], int]
    action: str
    target: str


def store_demonstration(session: Session, write: DemonstrationWrite) -> tuple[int, int]:
    """Store one demonstration in the session's transaction (not committed); return the new
    revision and the demonstration's id."""
    if not write.counts or any(n <= 0 for n in write.counts.values()):
        raise ValueError("a demonstration adds at least one count, each n > 0")
    connection = session.connection()
    dialect = connection.dialect
    created_at = _datetime_binder(dialect)(write.created_at)
    cursor = connection.connection.driver_connection.cursor()  # type: ignore[union-attr]
    try:
        cursor.execute(_BUMP_REVISION)
        revision = int(cursor.fetchone()[0])
        if dialect.name == "sqlite":
            return revision, _store_on_sqlite(cursor, write, created_at)
        cursor.execute(_POSTGRES_REST, {
            "object_id": write.object_id, "sequence": write.sequence, "start": write.start,
            "goal": write.goal, "subject": write.subject, "operator": write.operator,
            "notes": write.notes, "created_at": created_at, "token_id": write.token_id,
            "stream_id": write.stream_id, "states": [s for s, _, _ in write.counts],
            "goals": [g for _, g, _ in write.counts], "actions": [a for _, _, a in write.counts],
            "counts": list(write.counts.values()), "action": write.action,
            "target": write.target[:256]})
        return revision, int(cursor.fetchone()[0])
    finally:
        cursor.close()


def _store_on_sqlite(cursor: Any, write: DemonstrationWrite, created_at: object) -> int:
    """The four statements after the revision bump; the demonstration's id."""
    cursor.execute(_INSERT_DEMONSTRATION, (
        write.object_id, write.sequence, write.start, write.goal, write.subject, write.operator,
        write.notes, created_at, write.token_id, write.stream_id))
    demonstration_id = int(cursor.lastrowid)
    cursor.executemany(_ADD_COUNT, [(write.object_id, s, g, a, n)
                                    for (s, g, a), n in write.counts.items()])
    cursor.execute(_RELEASE_CLAIM, (write.object_id, write.start, write.goal))
    cursor.execute(_LOG_WRITE, (created_at, write.token_id, write.action, write.target[:256]))
    return demonstration_id


@lru_cache(maxsize=4)
def _datetime_binder(dialect: Dialect) -> Callable[[datetime], object]:
    """A datetime as the dialect stores the log's timestamps (`types.UtcDateTime`: UTC; on
    SQLite the text SQLAlchemy writes there, so both paths store the same)."""
    column_type = DemonstrationRow.__table__.c.created_at.type
    processor = column_type.dialect_impl(dialect).bind_processor(dialect)
    return processor if processor is not None else (lambda moment: moment)
