"""An API token's row by its hash, read on a pooled DB-API connection: every authenticated
request makes this one SELECT, so it skips the ORM session around it (BEGIN, the query's
construction, ROLLBACK), which cost several times the statement (issue 12)."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import Engine

from app.db.driver_errors import driver_errors


@dataclass(frozen=True, slots=True)
class StoredToken:
    """What a request needs of its token's row."""

    id: int
    name: str
    role: str
    revoked: bool


_SELECT = "SELECT id, name, role, revoked_at IS NOT NULL FROM api_tokens WHERE token_hash = {}"


def find_token(engine: Engine, token_hash: str) -> StoredToken | None:
    """The token stored with this hash, revoked or not; None if there is none. One statement,
    consistent by itself: it sees every revocation committed before it began."""
    placeholder = "?" if engine.dialect.name == "sqlite" else "%s"
    connection = engine.raw_connection()
    try:
        with driver_errors(engine.dialect, connection.invalidate):
            cursor = connection.cursor()
            try:
                cursor.execute(_SELECT.format(placeholder), (token_hash,))
                row = cursor.fetchone()
            finally:
                cursor.close()
    finally:
        connection.close()  # back to the pool, which rolls back whatever the driver began
    return None if row is None else StoredToken(int(row[0]), row[1], row[2], bool(row[3]))
