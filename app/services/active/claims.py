"""Leases on queries so that several recording stations never record the same one at once."""

from __future__ import annotations

from collections.abc import Collection
from datetime import datetime, timedelta

from pydantic import BaseModel
from sqlalchemy import delete, select, tuple_
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.tables import QueryClaimRow
from app.errors import InvalidInput, NotFound
from app.services.active.queries import MAX_LIMIT, QueryPublic, ranked
from app.services.auth import Identity
from app.services.lab.cache import LabCache
from app.services.limits import MAX_NAME_LENGTH, clean_text

MAX_LEASE_SECONDS = 24 * 3600


class ClaimPublic(BaseModel):
    """A leased query and when the lease ends."""

    query: QueryPublic
    station: str
    expires_at: datetime


def claim(
    *, session: Session, cache: LabCache, identity: Identity | None, object_id: str | None,
    station: str = "", lease_seconds: int | None = None, default_lease_seconds: int,
    now: datetime,
) -> ClaimPublic:
    """Lease the best query nobody holds for `lease_seconds` from `now` on, by the query strategy.

    The lease lasts `lease_seconds` (default: the lab's `default_lease_seconds`); the lab's query
    strategy counts the held ones as recorded (`queries.ranked`): k stations get k queries chosen
    jointly. Leases ended by `now` no longer count. The station is named after the token unless
    given.
    """
    station = clean_text(station or (identity.name if identity else ""), "station",
                         limit=MAX_NAME_LENGTH)
    lease_seconds = lease_seconds or default_lease_seconds
    if not 1 <= lease_seconds <= MAX_LEASE_SECONDS:
        raise InvalidInput(f"lease_seconds must be between 1 and {MAX_LEASE_SECONDS}",
                           ("body", "lease_seconds"))
    session.execute(delete(QueryClaimRow).where(QueryClaimRow.expires_at <= now))
    held = sorted((o, s, g) for o, s, g in session.execute(
        select(QueryClaimRow.object_id, QueryClaimRow.state, QueryClaimRow.goal)))
    expires = now + timedelta(seconds=lease_seconds)
    for query in ranked(cache.current(), object_id=object_id, limit=MAX_LIMIT, pending=held):
        try:
            with session.begin_nested():  # another station may take the same one right now
                session.add(QueryClaimRow(
                    object_id=query.object, state=query.start, goal=query.goal,
                    token_id=identity.token_id if identity else None, station=station,
                    claimed_at=now, expires_at=expires))
        except IntegrityError:
            continue
        return ClaimPublic(query=query, station=station, expires_at=expires)
    raise NotFound("every query is claimed by another station right now", ("body", "object"))


def release(session: Session, object_id: str, start: int, goal: int) -> bool:
    """End the lease on a query if there is one (a submission ends its own); whether there was."""
    return release_all(session, [(object_id, start, goal)]) > 0


def release_all(session: Session, queries: Collection[tuple[str, int, int]]) -> int:
    """End the leases on these (object, start, goal) queries in one statement.

    How many there were.
    """
    if not queries:
        return 0
    result = session.connection().execute(delete(QueryClaimRow).where(  # past the ORM
        tuple_(QueryClaimRow.object_id, QueryClaimRow.state, QueryClaimRow.goal).in_(
            sorted(set(queries)))))
    return int(result.rowcount)


def give_back(session: Session, object_id: str, start: int, goal: int) -> None:
    """End a lease before its time (a station changed its mind); NotFound if there is none."""
    if not release(session, object_id, start, goal):
        raise NotFound(f"no claim on {object_id} {start} -> {goal}", ("path", "goal"))
