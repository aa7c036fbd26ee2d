"""`inhand db check` (backup, dump and load: tests/db/test_transfer.py)."""

from __future__ import annotations

import re

from sqlalchemy import update

from app.db.engine import session_scope
from app.db.tables import CountRow
from tests.cli.runner import run


def test_db_check_reports_tampered_counts(database_url: str) -> None:
    run("demo", "add", "--object", "ball", "--sequence", "24-14", "--subject", "S1",
        database_url=database_url)
    with session_scope(database_url, write=True) as session:
        session.execute(update(CountRow).values(count=5))
    result = run("db", "check", database_url=database_url)
    assert result.exit_code == 1
    assert "1 count(s) differ" in result.output
    assert re.search(r"^ball +24 +14 +14 +5 +1$", result.output, re.MULTILINE)  # stored, recount
