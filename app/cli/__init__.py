"""The `inhand` command line: the same services as the REST API, human-readable or --json."""

from __future__ import annotations

from importlib.metadata import version
from typing import Annotated

import typer

from app.cli import (
    database,
    demos,
    figures,
    glove,
    model_commands,
    robot,
    seed,
    serve,
    settings,
    simulate,
    tokens,
    viewer,
)

app = typer.Typer(
    help="Plan and learn in-hand manipulation as sequences of Feix grasp types.",
    no_args_is_help=True,
    add_completion=False,
)


def _print_version(asked: bool) -> None:
    """Print the installed package's version and stop."""
    if asked:
        typer.echo(f"inhand {version('inhand')}")
        raise typer.Exit()


@app.callback()
def _options(
    _version: Annotated[bool, typer.Option(
        "--version", callback=_print_version, is_eager=True,
        help="Print the installed version and exit.")] = False,
) -> None:
    """The options that come before any command."""


model_commands.register(app)
serve.register(app)
simulate.register(app)
settings.register(app)
figures.register(app)
robot.register(app)
glove.register(app)
viewer.register(app)
app.add_typer(database.app, name="db")
app.add_typer(demos.app, name="demo")
app.add_typer(tokens.app, name="token")
app.add_typer(seed.app, name="seed")


def main() -> None:
    """Entry point of the `inhand` script."""
    app()
