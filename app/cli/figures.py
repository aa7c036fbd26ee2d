"""`inhand figure entropy|graph`: the Progress page's figures as PNG files, from the lab's
database (the same services as GET /progress/entropy and GET /graph)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import DatabaseOption, open_lab, user_errors
from app.figures.progress import draw_entropy_report, draw_transition_graph
from app.services import graph
from app.services.active import progress

figure_app = typer.Typer(help="Save the Progress page's figures as PNG.", no_args_is_help=True)

ObjectOption = Annotated[str, typer.Option("--object", help="object id, e.g. ball")]
OutputOption = Annotated[Path, typer.Option("--output", "-o", help="PNG file to write")]


@figure_app.command("entropy")
def entropy_figure(
    object_id: ObjectOption, output: OutputOption,
    bins: Annotated[int, typer.Option(help="bins of each histogram")] = 20,
    database_url: DatabaseOption = None,
) -> None:
    """Fig. 8: histograms of H' over parent sets before and after learning, and of Delta."""
    _, cache = open_lab(database_url)
    with user_errors():
        report = progress.entropy_report(cache.current(), object_id=object_id, bins=bins)
    draw_entropy_report(report, output)
    typer.echo(f"wrote {output}")


@figure_app.command("graph")
def graph_figure(
    output: OutputOption,
    object_id: Annotated[str | None, typer.Option(
        "--object", help="only what this object allows (omit: object independent, Fig. 6)")] = None,
    database_url: DatabaseOption = None,
) -> None:
    """Fig. 6: the Grasp Transition Graph, its nodes coloured by group (A: the hubs)."""
    _, cache = open_lab(database_url)
    with user_errors():
        found = graph.transition_graph(cache.current(), object_id=object_id)
    draw_transition_graph(found, output)
    typer.echo(f"wrote {output}")


def register(app: typer.Typer) -> None:
    """Add `figure entropy` and `figure graph` to the CLI."""
    app.add_typer(figure_app, name="figure")
