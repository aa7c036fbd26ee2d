"""The stored model revision, read on every request at the cost of microseconds.

Every request must see every write acknowledged before it started, by any process, so each one
compares the stored revision with its cached model's (`services.lab_cache`). Doing that with a
pooled session costs a checkout, BEGIN, SELECT and ROLLBACK. Here one connection is held per
process for this alone, outside any transaction:

- SQLite: `PRAGMA data_version` changes whenever another connection (of any process) committed;
  it is read from the shared WAL index without touching the tables, so the SELECT of the
  revision runs only after a commit.
- PostgreSQL: the SELECT itself, in autocommit mode: one round trip, no transaction around it.

A connection the server dropped (a restart, a network cut) is replaced once, at once.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any

from sqlalchemy import Engine

from app.db.repository import REVISION_QUERY


class RevisionProbe:
    """The stored revision of one database, read on a connection held for the purpose."""

    def __init__(self, engine: Engine) -> None:
        self._engine = engine
        self._sqlite = engine.dialect.name == "sqlite"
        self._query = str(REVISION_QUERY.compile(
            dialect=engine.dialect, compile_kwargs={"literal_binds": True}))
        self._lock = threading.Lock()
        self._held: Any = None  # the pool's wrapper, detached: keeps the connection alive
        self._connection: Any = None  # the DB-API connection, opened on first use
        self._closer: weakref.finalize | None = None  # closes it, at the latest when collected
        self._data_version: int | None = None  # SQLite: at the last read of the revision
        self._revision = 0

    def revision(self) -> int:
        """The revision of the stored model as last committed (0 before the first write)."""
        with self._lock:
            try:
                return self._read()
            except self._engine.dialect.loaded_dbapi.Error:
                self._discard()
                return self._read()  # a fresh connection; a second failure is the caller's

    def close(self) -> None:
        """Close the held connection (the next read opens another)."""
        with self._lock:
            self._discard()

    def _read(self) -> int:
        if self._connection is None:
            self._held, self._connection = self._open()
            self._closer = weakref.finalize(self, _close_quietly, self._connection,
                                            self._engine.dialect.loaded_dbapi.Error)
        cursor = self._connection.cursor()
        try:
            if self._sqlite:
                version = int(cursor.execute("PRAGMA data_version").fetchone()[0])
                if version == self._data_version:
                    return self._revision
                # data_version first: a commit between the two reads moves it again, so the
                # next request reads the revision anew rather than trusting a stale one.
                self._data_version = version
            cursor.execute(self._query)
            row = cursor.fetchone()
            self._revision = int(row[0]) if row and row[0] is not None else 0
            return self._revision
        finally:
            cursor.close()

    def _open(self) -> tuple[Any, Any]:
        """A DB-API connection of the engine's (its connect-time settings applied), taken out
        of the pool for good and outside any transaction; with its pool wrapper."""
        held = self._engine.raw_connection()
        held.detach()
        connection = held.dbapi_connection
        if not self._sqlite:  # SQLite's is in autocommit already (engine._configure_sqlite)
            connection.rollback()  # the pool's pre-ping may have begun one
            connection.autocommit = True
        self._data_version = None
        return held, connection

    def _discard(self) -> None:
        if self._closer is not None:
            self._closer()
        self._closer = self._held = self._connection = None
        self._data_version = None


def _close_quietly(connection: Any, error: type[Exception]) -> None:
    """Close a DB-API connection that may be gone already (a probe dropped or collected: a
    connection left open is a ResourceWarning, and a server-side session)."""
    try:
        connection.close()
    except error:
        pass
