"""An API token's row by its hash.

Every authenticated request makes this one SELECT, so it runs on a connection held for it
(`db.held_connection`), outside any transaction: one round trip, where a pooled connection cost a
checkout and its pre-ping, and on PostgreSQL a BEGIN and a ROLLBACK too.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from sqlalchemy import Engine

from app.db.driver_errors import driver_errors
from app.db.held_connection import HeldConnection


@dataclass(frozen=True, slots=True)
class StoredToken:
    """What a request needs of its token's row."""

    id: int
    name: str
    role: str
    revoked: bool


_SELECT = "SELECT id, name, role, revoked_at IS NOT NULL FROM api_tokens WHERE token_hash = {}"


@lru_cache(maxsize=8)
def _held(engine: Engine) -> HeldConnection:
    """The process's connection for token lookups in this engine's database."""
    return HeldConnection(engine)


def find_token(engine: Engine, token_hash: str) -> StoredToken | None:
    """The token stored with this hash, revoked or not; None if there is none.

    One statement in autocommit mode, consistent by itself: it sees every revocation committed
    before it began.
    """
    query = _SELECT.format("?" if engine.dialect.name == "sqlite" else "%s")
    held = _held(engine)
    with driver_errors(engine.dialect, lambda _error: held.close()):
        row = held.run(lambda cursor: cursor.execute(query, (token_hash,)).fetchone())
    return None if row is None else StoredToken(int(row[0]), row[1], row[2], bool(row[3]))
