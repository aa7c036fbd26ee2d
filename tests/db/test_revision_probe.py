"""The per-request revision check on a held connection: every commit of any connection shows
at the next read, and a connection the server dropped is replaced at once."""

from __future__ import annotations

import sqlite3

import pytest

from app.db.engine import get_engine, session_scope
from app.db.repository import bump_revision, read_revision
from app.db.revision_probe import RevisionProbe


def _bump(database_url: str) -> int:
    with session_scope(database_url, write=True) as session:
        return bump_revision(session)


def test_the_probe_reads_every_commit_of_another_connection(database_url: str) -> None:
    probe = RevisionProbe(get_engine(database_url))
    assert probe.revision() == 0
    assert probe.revision() == 0  # nothing committed: the same (SQLite: no SELECT at all)
    for expected in range(1, 4):
        assert _bump(database_url) == expected
        assert probe.revision() == expected
    probe.close()


def test_a_rolled_back_write_does_not_move_the_revision(database_url: str) -> None:
    probe = RevisionProbe(get_engine(database_url))
    with pytest.raises(RuntimeError), session_scope(database_url, write=True) as session:
        bump_revision(session)
        raise RuntimeError("the request failed")
    assert probe.revision() == 0
    probe.close()


def test_a_commit_by_a_connection_of_no_engine_is_seen(database_url: str) -> None:
    """Another process writes through its own connection: only the database tells."""
    if not database_url.startswith("sqlite"):
        pytest.skip("a raw sqlite3 connection stands for another process")
    probe = RevisionProbe(get_engine(database_url))
    assert probe.revision() == 0
    other = sqlite3.connect(database_url.removeprefix("sqlite:///"), isolation_level=None)
    other.execute("UPDATE hyperparameters SET revision = revision + 5 WHERE id = 1")
    other.close()
    assert probe.revision() == 5
    probe.close()


def test_the_probe_opens_a_new_connection_when_its_own_was_dropped(database_url: str) -> None:
    probe = RevisionProbe(get_engine(database_url))
    assert probe.revision() == 0
    if database_url.startswith("postgresql"):
        from tests.postgres import terminate_connections

        assert terminate_connections(database_url) >= 1
    else:
        probe._held._connection.close()  # noqa: SLF001 - what a dropped connection looks like
    _bump(database_url)
    assert probe.revision() == 1
    with session_scope(database_url, snapshot=True) as session:
        assert read_revision(session) == 1
    probe.close()
