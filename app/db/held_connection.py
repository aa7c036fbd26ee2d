"""One DB-API connection per purpose, held outside the pool, for a request's one-statement reads.

The revision check and the token lookup run outside any transaction: a pooled connection costs a
checkout with its pre-ping, and on PostgreSQL a BEGIN and a ROLLBACK, each a round trip, around a
statement that is consistent by itself.

A connection the server dropped (a restart, a network cut) is replaced once, at once.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

from sqlalchemy import Engine

Result = TypeVar("Result")


class HeldConnection:
    """A DB-API connection of one engine in autocommit mode, opened on first use.

    One statement at a time (a lock: its users' statements take microseconds).
    """

    def __init__(self, engine: Engine) -> None:
        self._engine = engine
        self._lock = threading.Lock()
        self._held: Any = None  # the pool's wrapper, detached: keeps the connection alive
        self._connection: Any = None  # the DB-API connection
        self._closer: weakref.finalize | None = None  # closes it, at the latest when collected
        #: How many connections were opened so far: a reader's state tied to the connection
        #: (SQLite's data_version) is void once this moves.
        self.opened = 0

    def run(self, read: Callable[[Any], Result]) -> Result:
        """`read(cursor)` on the held connection.

        On a driver error the connection is replaced and `read` runs once more (a second
        failure is the caller's).
        """
        with self._lock:
            try:
                return self._run(read)
            except self._engine.dialect.loaded_dbapi.Error:
                self._discard()
                return self._run(read)

    def close(self) -> None:
        """Close the held connection (the next read opens another)."""
        with self._lock:
            self._discard()

    def _run(self, read: Callable[[Any], Result]) -> Result:
        if self._connection is None:
            self._held, self._connection = self._open()
            self._closer = weakref.finalize(self, _close_quietly, self._connection,
                                            self._engine.dialect.loaded_dbapi.Error)
        cursor = self._connection.cursor()
        try:
            return read(cursor)
        finally:
            cursor.close()

    def _open(self) -> tuple[Any, Any]:
        """A DB-API connection of the engine's, out of the pool for good; with its pool wrapper.

        Its connect-time settings are applied, and it stands outside any transaction.
        """
        held = self._engine.raw_connection()
        held.detach()
        connection = held.dbapi_connection
        if self._engine.dialect.name != "sqlite":  # SQLite's is in autocommit already
            connection.rollback()  # the pool's pre-ping may have begun one
            connection.autocommit = True
        self.opened += 1
        return held, connection

    def _discard(self) -> None:
        if self._closer is not None:
            self._closer()
        self._closer = self._held = self._connection = None


def _close_quietly(connection: Any, error: type[Exception]) -> None:
    """Close a DB-API connection that may be gone already.

    A held one may be dropped or collected: a connection left open is a ResourceWarning, and a
    server-side session.
    """
    try:
        connection.close()
    except error:
        pass
