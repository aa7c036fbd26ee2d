"""The `inhand` command line, run in-process."""

from __future__ import annotations

from click.testing import Result
from typer.testing import CliRunner

from app.cli import app

runner = CliRunner()


def run(*args: str, database_url: str | None = None) -> Result:
    """Run `inhand ARGS`, on the lab at `database_url` if given."""
    url = [] if database_url is None else ["--database-url", database_url]
    return runner.invoke(app, [*args, *url])
