"""`inhand serve` refuses what cannot work before it starts anything."""

from __future__ import annotations

from tests.cli.runner import run


def test_several_workers_cannot_share_the_viewer(database_url: str) -> None:
    result = run("serve", "--workers", "2", "--viewer-port", "8080", database_url=database_url)
    assert result.exit_code == 2
    assert "--viewer-port 0" in result.output
