"""The `inhand` command line: the same services as the REST API, human-readable or --json.

The whole command tree is assembled here, grouped by what a user comes to do: serve the lab,
plan, look after the lab's model, record demonstrations, robot executions and glove streams,
run experiments and figures, and keep the database, the viewer's assets and the tokens.
"""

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
from app.cli.common import command_group

app = command_group("Plan and learn in-hand manipulation as sequences of Feix grasp types.")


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


lab = command_group("The lab's model: grasps, settings, progress, graph, export.")
for command in (model_commands.taxonomy, settings.settings, robot.progress, robot.agreement,
                model_commands.graph, model_commands.export):
    lab.command()(command)
demos.app.command("next")(model_commands.next_queries)
glove_app = command_group("Recognise sequences in glove recordings, calibrate subjects.")
glove_app.command()(glove.recognise)
glove_app.command()(glove.calibrate)
simulate.experiment_app.command("simulate")(simulate.simulate)
database.app.command("derive-seed")(seed.derive)

app.command()(serve.serve)
app.command()(model_commands.plan)
app.add_typer(lab, name="lab")
app.add_typer(demos.app, name="demo")
app.add_typer(robot.robot_app, name="robot")
app.add_typer(glove_app, name="glove")
app.add_typer(simulate.experiment_app, name="experiment")
app.add_typer(figures.figure_app, name="figure")
app.add_typer(viewer.viewer_app, name="viewer")
app.add_typer(database.app, name="db")
app.add_typer(tokens.app, name="token")


def main() -> None:
    """Entry point of the `inhand` script."""
    app()
