"""`inhand token create|list|revoke`."""

from __future__ import annotations

from sqlalchemy import select

from app.db.engine import session_scope
from app.db.tables import WriteLogRow
from tests.cli.runner import run


def test_token_commands_are_in_the_write_log(database_url: str) -> None:
    created = run("token", "create", "--role", "operator", "--name", "station-1",
                  database_url=database_url)
    assert created.exit_code == 0 and created.output.startswith("inh_")
    assert run("token", "revoke", "1", database_url=database_url).exit_code == 0
    with session_scope(database_url) as session:
        log = [(e.action, e.target, e.token_id)
               for e in session.scalars(select(WriteLogRow).order_by(WriteLogRow.id))]
    assert log == [("token.create", "1 operator station-1", None), ("token.revoke", "1", None)]
