"""Demonstrations' writes (POST /demonstrations and /batch) on the DB-API connection.

Storing demonstrations bumps the revision, inserts their log rows, adds their counts (eq. 17),
releases the claims on their queries and logs the writes, all in the session's one
transaction. Built and run through SQLAlchemy each of those statements costs ten times what the
driver does with it, so here they are fixed SQL sent on the session's own DB-API connection (the
drivers keep them prepared), whether one demonstration or a batch of a thousand:

- the revision bump first (`db.repository.bump_revision`): on PostgreSQL it takes the
  writers' row lock (as every model-changing write does, so concurrent writers of several
  processes queue on it and never deadlock on count rows), and the caller checks the
  demonstrations against the model at the revision before it, which then nobody can move;
- then `store_demonstrations`: on SQLite one INSERT per log row, then one executemany per
  table, each row a few microseconds inside the database; on PostgreSQL one round trip, a
  data-modifying CTE doing the rest, the rows arriving as arrays.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from functools import lru_cache
from typing import Any

from sqlalchemy import Dialect
from sqlalchemy.orm import Session

from app.db.driver_errors import driver_errors
from app.db.tables import DemonstrationRow

_INSERT_DEMONSTRATION = (
    "INSERT INTO demonstrations (object_id, sequence, start, goal, subject, operator, notes, "
    "created_at, token_id, stream_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
_ADD_COUNT = (
    "INSERT INTO counts (object_id, state, goal, action, count) VALUES (?, ?, ?, ?, ?) "
    "ON CONFLICT (object_id, state, goal, action) DO UPDATE SET count = count + excluded.count")
_RELEASE_CLAIM = "DELETE FROM query_claims WHERE object_id = ? AND state = ? AND goal = ?"
_LOG_WRITE = "INSERT INTO write_log (created_at, token_id, action, target) VALUES (?, ?, ?, ?)"

#: PostgreSQL: everything but the revision bump in one round trip, each table's rows as arrays
#: (one element per row). The log rows are inserted in the order given, so their ids, drawn
#: from the sequence in that order, sorted are the ids of the demonstrations as given.
_POSTGRES_REST = """
WITH demonstration AS (
    INSERT INTO demonstrations (object_id, sequence, start, goal, subject, operator, notes,
                                created_at, token_id, stream_id)
    SELECT o, q, s, g, sub, op, n, %(created_at)s::timestamptz, %(token_id)s::integer, st
    FROM unnest(%(objects)s::text[], %(sequences)s::text[], %(starts)s::integer[],
                %(goals)s::integer[], %(subjects)s::text[], %(operators)s::text[],
                %(notes)s::text[], %(streams)s::text[])
         WITH ORDINALITY AS given(o, q, s, g, sub, op, n, st, k)
    ORDER BY k
    RETURNING id
), counted AS (
    INSERT INTO counts (object_id, state, goal, action, count)
    SELECT o, s, g, a, n
    FROM unnest(%(count_objects)s::text[], %(count_states)s::integer[],
                %(count_goals)s::integer[], %(count_actions)s::integer[],
                %(counts)s::integer[]) AS added(o, s, g, a, n)
    ON CONFLICT (object_id, state, goal, action)
    DO UPDATE SET count = counts.count + excluded.count
), released AS (
    DELETE FROM query_claims AS claim
    USING unnest(%(objects)s::text[], %(starts)s::integer[], %(goals)s::integer[])
          AS recorded(o, s, g)
    WHERE claim.object_id = recorded.o AND claim.state = recorded.s AND claim.goal = recorded.g
), logged AS (
    INSERT INTO write_log (created_at, token_id, action, target)
    SELECT %(created_at)s::timestamptz, %(token_id)s::integer, %(action)s::text, t
    FROM unnest(%(targets)s::text[]) WITH ORDINALITY AS written(t, k)
    ORDER BY k
)
SELECT id FROM demonstration ORDER BY id
"""


@dataclass(frozen=True, slots=True)
class DemonstrationWrite:
    """What one demonstration stores: its log row, its counts and its write-log target."""

    object_id: str
    sequence: str
    start: int
    goal: int
    subject: str
    operator: str
    notes: str
    stream_id: str | None
    #: n added to N[object, state, goal, action] for each (state, goal, action), n > 0.
    counts: Mapping[tuple[int, int, int], int]
    target: str


def store_demonstrations(
    session: Session, writes: Sequence[DemonstrationWrite], *, created_at: datetime,
    token_id: int | None, action: str,
) -> list[int]:
    """Store demonstrations in the session's transaction (not committed); their ids, in order.

    After its `bump_revision`, all created at `created_at` by token `token_id`; the ids are in the
    order given.
    """
    if not writes or any(not w.counts or any(n <= 0 for n in w.counts.values())
                         for w in writes):
        raise ValueError("each demonstration adds at least one count, each n > 0")
    connection = session.connection()
    dialect = connection.dialect
    stamp = _datetime_binder(dialect)(created_at)
    counts: Counter[tuple[str, int, int, int]] = Counter()
    for w in writes:
        for (s, g, a), n in w.counts.items():
            counts[w.object_id, s, g, a] += n
    driver_connection = connection.connection.driver_connection
    store = _store_on_sqlite if dialect.name == "sqlite" else _store_on_postgres
    with driver_errors(dialect, connection.invalidate):
        cursor = driver_connection.cursor()
        try:
            return store(cursor, writes, counts, stamp, token_id, action)
        finally:
            cursor.close()


def _store_on_postgres(
    cursor: Any, writes: Sequence[DemonstrationWrite],
    counts: Mapping[tuple[str, int, int, int], int], stamp: object, token_id: int | None,
    action: str,
) -> list[int]:
    """One data-modifying CTE, each table's rows as arrays; the demonstrations' ids."""
    cursor.execute(_POSTGRES_REST, {
        "created_at": stamp, "token_id": token_id, "action": action,
        "objects": [w.object_id for w in writes], "sequences": [w.sequence for w in writes],
        "starts": [w.start for w in writes], "goals": [w.goal for w in writes],
        "subjects": [w.subject for w in writes], "operators": [w.operator for w in writes],
        "notes": [w.notes for w in writes], "streams": [w.stream_id for w in writes],
        "count_objects": [m for m, _, _, _ in counts],
        "count_states": [s for _, s, _, _ in counts],
        "count_goals": [g for _, _, g, _ in counts],
        "count_actions": [a for _, _, _, a in counts], "counts": list(counts.values()),
        "targets": [w.target[:256] for w in writes]})
    return [int(row[0]) for row in cursor.fetchall()]


def _store_on_sqlite(
    cursor: Any, writes: Sequence[DemonstrationWrite],
    counts: Mapping[tuple[str, int, int, int], int], stamp: object, token_id: int | None,
    action: str,
) -> list[int]:
    """One INSERT per log row, then one executemany per table; the demonstrations' ids.

    executemany would not report the log rows' ids.
    """
    ids = []
    for w in writes:
        cursor.execute(_INSERT_DEMONSTRATION, (
            w.object_id, w.sequence, w.start, w.goal, w.subject, w.operator, w.notes, stamp,
            token_id, w.stream_id))
        ids.append(int(cursor.lastrowid))
    cursor.executemany(_ADD_COUNT, [(*key, n) for key, n in counts.items()])
    cursor.executemany(_RELEASE_CLAIM, [(w.object_id, w.start, w.goal) for w in writes])
    cursor.executemany(_LOG_WRITE, [(stamp, token_id, action, w.target[:256]) for w in writes])
    return ids


@lru_cache(maxsize=4)
def _datetime_binder(dialect: Dialect) -> Callable[[datetime], object]:
    """A datetime as the dialect stores the log's timestamps, so that both paths store the same.

    `types.UtcDateTime`: UTC; on SQLite the text SQLAlchemy writes there.
    """
    column_type = DemonstrationRow.__table__.c.created_at.type
    processor = column_type.dialect_impl(dialect).bind_processor(dialect)
    return processor if processor is not None else (lambda moment: moment)
