"""UtcDateTime: aware datetimes in, aware UTC datetimes out, on SQLite and PostgreSQL alike."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta, timezone

import pytest
from sqlalchemy import Column, Integer, MetaData, Table, create_engine, insert, select
from sqlalchemy.exc import StatementError

from app.db.engine import normalize_url
from app.db.types import UtcDateTime

EVENTS = Table("utc_events", MetaData(), Column("id", Integer, primary_key=True),
               Column("at", UtcDateTime(), nullable=True))


def test_a_datetime_comes_back_aware_in_utc(database_url: str) -> None:
    engine = create_engine(normalize_url(database_url))
    EVENTS.create(engine)
    berlin = datetime(2026, 12, 13, 21, 30, 15, 123456, tzinfo=timezone(timedelta(hours=1)))
    with engine.begin() as connection:
        connection.execute(insert(EVENTS), [{"id": 1, "at": berlin}, {"id": 2, "at": None}])
        rows = connection.execute(select(EVENTS.c.at).order_by(EVENTS.c.id)).scalars().all()
        with pytest.raises(StatementError, match="naive datetime"):
            connection.execute(insert(EVENTS), {"id": 3, "at": datetime(2026, 12, 13)})
    engine.dispose()
    assert rows == [berlin, None]
    assert rows[0].tzinfo is UTC and rows[0].isoformat() == "2026-12-13T20:30:15.123456+00:00"
