"""Statements sent past SQLAlchemy to the driver fail as SQLAlchemy's errors (so the API's 503
handler answers them) and drop a lost connection from the pool."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from sqlalchemy import create_engine
from sqlalchemy.exc import DBAPIError, IntegrityError, OperationalError

from app.db.driver_errors import driver_errors


def test_a_driver_error_is_raised_as_sqlalchemys_of_the_same_name(tmp_path: Path) -> None:
    dialect = create_engine(f"sqlite:///{tmp_path / 'lab.db'}").dialect
    invalidated: list[BaseException] = []
    with pytest.raises(OperationalError) as raised, driver_errors(dialect, invalidated.append):
        raise sqlite3.OperationalError("database is locked")
    assert isinstance(raised.value.orig, sqlite3.OperationalError)
    with pytest.raises(IntegrityError), driver_errors(dialect, invalidated.append):
        raise sqlite3.IntegrityError("UNIQUE constraint failed")
    assert invalidated == []  # neither lost the connection


def test_a_lost_connection_is_invalidated_before_the_error_goes_on(tmp_path: Path) -> None:
    dialect = create_engine(f"sqlite:///{tmp_path / 'lab.db'}").dialect
    invalidated: list[BaseException] = []
    lost = sqlite3.ProgrammingError("Cannot operate on a closed database.")
    with pytest.raises(DBAPIError) as raised, driver_errors(dialect, invalidated.append):
        raise lost
    assert invalidated == [lost] and raised.value.connection_invalidated
