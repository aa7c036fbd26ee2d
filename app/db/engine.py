"""Engines and sessions: one engine per database URL, one transaction per unit of work."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import lru_cache

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.orm import Session, sessionmaker

#: How long a SQLite writer waits for another writer's lock before giving up (ms).
SQLITE_BUSY_TIMEOUT_MS = 15000


def _configure_sqlite(dbapi_connection, _record) -> None:  # type: ignore[no-untyped-def]
    """WAL lets readers run beside the single writer.

    Foreign keys are off by default. pysqlite's own transaction handling is switched off so that
    `_begin_sqlite` makes every SQLAlchemy transaction a real one: reads included, hence a
    consistent snapshot.
    """
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
    cursor.close()


def _begin_sqlite(connection) -> None:  # type: ignore[no-untyped-def]
    """BEGIN, or BEGIN IMMEDIATE for writers.

    They take the write lock (waiting up to the busy timeout) before reading, so a
    read-then-write never fails on a stale snapshot.
    """
    mode = connection.get_execution_options().get("sqlite_begin", "")
    connection.exec_driver_sql(f"BEGIN {mode}".strip())


def normalize_url(url: str) -> str:
    """Use psycopg 3 for plain postgresql:// URLs."""
    if url.startswith("postgresql://") or url.startswith("postgres://"):
        return "postgresql+psycopg://" + url.split("://", 1)[1]
    return url


@lru_cache(maxsize=8)
def get_engine(url: str) -> Engine:
    """The process's engine for a database URL."""
    url = normalize_url(url)
    if url.startswith("sqlite"):
        engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": 15})
        event.listen(engine, "connect", _configure_sqlite)
        event.listen(engine, "begin", _begin_sqlite)
        return engine
    return create_engine(url, pool_pre_ping=True, pool_size=10, max_overflow=20)


@lru_cache(maxsize=8)
def _session_factory(url: str) -> sessionmaker[Session]:
    return sessionmaker(bind=get_engine(url), expire_on_commit=False)


@lru_cache(maxsize=8)
def _writer_lock(url: str) -> threading.Lock:
    """Orders this process's writers to one database.

    Commits, and the cache updates that follow them, then happen in revision order, and threads
    queue here rather than on the database's own lock (where SQLite would give up after its busy
    timeout). A plain Lock: FastAPI may finish a request's session in another thread than the
    one that opened it.
    """
    return threading.Lock()


@contextmanager
def session_scope(url: str, *, snapshot: bool = False, write: bool = False) -> Iterator[Session]:
    """A session whose work commits once at the end, or rolls back on any error.

    snapshot=True: all its reads see one committed state (SQLite transactions always do;
    PostgreSQL needs REPEATABLE READ, which writers avoid so that they queue on row locks
    instead of failing with serialisation errors).
    write=True: one writer of this process at a time; on SQLite take the database's write lock
    at the start (BEGIN IMMEDIATE)."""
    if write:
        with _writer_lock(url), _session(url, {"sqlite_begin": "IMMEDIATE"}) as session:
            yield session
        return
    options = {"isolation_level": "REPEATABLE READ"} if snapshot else {}
    with _session(url, options) as session:
        yield session


@contextmanager
def _session(url: str, options: dict[str, str]) -> Iterator[Session]:
    """A session on `url` whose connection gets the dialect's share of `options`."""
    session = _session_factory(url)()
    dialect = session.get_bind().dialect.name
    wanted = {k: v for k, v in options.items()
              if (k == "sqlite_begin") == (dialect == "sqlite")}
    if wanted:
        session.connection(execution_options=wanted)
    try:
        yield session
        session.commit()
    except BaseException:
        session.rollback()
        raise
    finally:
        session.close()


def on_commit(session: Session, callback: Callable[[], None]) -> None:
    """Run `callback` once the session's transaction has committed (never on rollback).

    How in-process caches learn about a write without ever seeing uncommitted state.
    """
    session.info.setdefault("after_commit", []).append(callback)


@event.listens_for(Session, "after_commit")
def _run_after_commit(session: Session) -> None:
    for callback in session.info.pop("after_commit", []):
        callback()


@event.listens_for(Session, "after_rollback")
def _drop_after_commit(session: Session) -> None:
    session.info.pop("after_commit", None)
