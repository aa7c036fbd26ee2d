"""Fresh PostgreSQL lab databases for tests: one migrated, seeded template per test session,
copied with CREATE DATABASE ... TEMPLATE for every test and dropped after it.

The template and the copies carry a random suffix, so several test sessions (a developer's and
CI's, or pytest-xdist's workers) can share one server without touching each other's databases.
`finish` drops what is left at the end of a session (tests/conftest.py calls it).
"""

from __future__ import annotations

import os
import sys
import uuid
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from functools import lru_cache

from sqlalchemy import Engine, create_engine, make_url, text
from sqlalchemy.exc import OperationalError
from sqlalchemy.pool import NullPool

from app.db.engine import get_engine, normalize_url
from app.services.setup import prepare_database

#: The server the suite runs on, if any (tests/conftest.py reads the same variable).
TEST_DATABASE_URL = os.environ.get("INHAND_TEST_DATABASE_URL")
#: Prefix of every database these helpers create (a leftover one is safe to drop by hand).
DATABASE_PREFIX = "inhand_t_"


def admin_engine(url: str) -> Engine:
    """An autocommit engine on the maintenance database of `url` (CREATE/DROP DATABASE cannot
    run inside a transaction)."""
    return create_engine(normalize_url(url), poolclass=NullPool, isolation_level="AUTOCOMMIT")


def database_url(url: str, name: str) -> str:
    """`url` pointing at the database `name` on the same server."""
    return make_url(normalize_url(url)).set(database=name).render_as_string(hide_password=False)


def create_database(url: str, name: str, template: str | None = None) -> str:
    """Create database `name` (a copy of `template` if given) on the server of `url`; return
    its URL."""
    copy = f" TEMPLATE {template}" if template else ""
    admin = admin_engine(url)
    with admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"{copy}'))
    admin.dispose()
    return database_url(url, name)


def _drop(url: str, name: str) -> None:
    """DROP DATABASE `name`, terminating any connection left (a server subprocess, say)."""
    admin = admin_engine(url)
    with admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


def drop_database(url: str, name: str) -> None:
    """Close this process's pooled connections to database `name`, then drop it."""
    get_engine(database_url(url, name)).dispose()
    _drop(url, name)


#: Test databases are dropped here, beside the next tests: DROP DATABASE waits for a checkpoint,
#: up to a second or two on a busy server. The interpreter finishes queued drops before exiting.
_dropper = ThreadPoolExecutor(max_workers=1, thread_name_prefix="inhand-drop")


def _report_failed_drop(future: Future[None]) -> None:
    if future.exception() is not None:
        print(f"tests/postgres.py: a test database was not dropped: {future.exception()}",
              file=sys.stderr)


def drop_database_soon(url: str, name: str) -> None:
    """Close this process's connections to database `name` now and drop it in the background."""
    get_engine(database_url(url, name)).dispose()
    _dropper.submit(_drop, url, name).add_done_callback(_report_failed_drop)


#: (server URL, name) of the templates this process made, dropped by `finish`.
_templates: list[tuple[str, str]] = []


@lru_cache(maxsize=4)
def template_database(url: str) -> str:
    """The name of this session's migrated and seeded template on the server of `url`, built on
    first use and dropped by `finish`."""
    name = f"{DATABASE_PREFIX}template_{uuid.uuid4().hex[:12]}"
    try:
        template_url = create_database(url, name)
    except OperationalError as error:
        raise RuntimeError(f"PostgreSQL for the tests is unreachable at {url}") from error
    _templates.append((url, name))
    prepare_database(template_url)
    get_engine(template_url).dispose()  # a template must have no connections when copied
    return name


def finish() -> None:
    """At the end of a test session: wait for the queued drops, then drop this process's
    templates. Not left to the interpreter's exit: pytest-xdist kills a worker still busy 10 s
    after its session ends, and a loaded server's queued drops (a second or two each) left
    their databases and the templates behind."""
    _dropper.shutdown(wait=True)
    while _templates:
        drop_database(*_templates.pop())
    template_database.cache_clear()


def fresh_postgres_lab(url: str) -> Iterator[str]:
    """Yield the URL of a new database at the seeded state; drop it afterwards."""
    name = f"{DATABASE_PREFIX}{uuid.uuid4().hex}"
    lab_url = create_database(url, name, template=template_database(url))
    try:
        yield lab_url
    finally:
        drop_database_soon(url, name)


def empty_postgres_database(url: str) -> Iterator[str]:
    """Yield the URL of a new database without tables; drop it afterwards."""
    name = f"{DATABASE_PREFIX}{uuid.uuid4().hex}"
    empty_url = create_database(url, name)
    try:
        yield empty_url
    finally:
        drop_database_soon(url, name)


def terminate_connections(url: str) -> int:
    """Terminate every server process connected to the database of `url` (as a restarted
    PostgreSQL or a network cut would); return how many there were."""
    name = make_url(normalize_url(url)).database
    admin = admin_engine(url)
    with admin.connect() as connection:
        terminated = connection.scalar(text(
            "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity "
            "WHERE datname = :name AND pid <> pg_backend_pid()"), {"name": name})
    admin.dispose()
    return int(terminated or 0)
