"""`inhand serve` refuses what cannot work before it starts anything."""

from __future__ import annotations

from typer.testing import CliRunner

from app.cli import app


def test_several_workers_cannot_share_the_viewer(database_url: str) -> None:
    result = CliRunner().invoke(app, ["serve", "--workers", "2", "--viewer-port", "8080",
                                      "--database-url", database_url])
    assert result.exit_code == 2
    assert "--viewer-port 0" in result.output
