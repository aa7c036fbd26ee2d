"""The stored model revision, read on every request at the cost of microseconds.

Every request must see every write acknowledged before it started, by any process, so each one
compares the stored revision with its cached model's (`services.lab.cache`). Doing that with a
pooled session costs a checkout, BEGIN, SELECT and ROLLBACK. Here one connection is held per
process for this alone (`db.held_connection`), outside any transaction:

- SQLite: `PRAGMA data_version` changes whenever another connection (of any process) committed;
  it is read from the shared WAL index without touching the tables, so the SELECT of the
  revision runs only after a commit.
- PostgreSQL: the SELECT itself, in autocommit mode: one round trip, no transaction around it.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import Engine

from app.db.held_connection import HeldConnection
from app.db.repository import REVISION_QUERY


class RevisionProbe:
    """The stored revision of one database, read on a connection held for the purpose."""

    def __init__(self, engine: Engine) -> None:
        self._sqlite = engine.dialect.name == "sqlite"
        self._query = str(REVISION_QUERY.compile(
            dialect=engine.dialect, compile_kwargs={"literal_binds": True}))
        self._held = HeldConnection(engine)
        #: SQLite: (connection opened, data_version) at the last read of the revision.
        self._data_version: tuple[int, int] | None = None
        self._revision = 0

    def revision(self) -> int:
        """The revision of the stored model as last committed (0 before the first write)."""
        return self._held.run(self._read)

    def close(self) -> None:
        """Close the held connection (the next read opens another)."""
        self._held.close()

    def _read(self, cursor: Any) -> int:
        if self._sqlite:
            version = (self._held.opened,
                       int(cursor.execute("PRAGMA data_version").fetchone()[0]))
            if version == self._data_version:
                return self._revision
            # data_version first: a commit between the two reads moves it again, so the
            # next request reads the revision anew rather than trusting a stale one.
            self._data_version = version
        cursor.execute(self._query)
        row = cursor.fetchone()
        self._revision = int(row[0]) if row and row[0] is not None else 0
        return self._revision
