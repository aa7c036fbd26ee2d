"""`inhand figure entropy|graph`: the Progress page's figures as PNG files, from the database.

Drawn by the same services as GET /progress/entropy and GET /graph.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import DatabaseOption, ObjectOption, command_group, read_lab
from app.figures.progress import draw_entropy_report, draw_transition_graph
from app.services import graph
from app.services.active import progress

figure_app = command_group("Save the Progress page's figures as PNG.")

OutputOption = Annotated[Path, typer.Option("--output", "-o", metavar="FILE",
                                            help="PNG file to write")]


@figure_app.command("entropy")
def entropy_figure(
    object_id: ObjectOption, output: OutputOption,
    bins: Annotated[int, typer.Option(metavar="N", help="bins of each histogram")] = 20,
    database_url: DatabaseOption = None,
) -> None:
    """Histograms of H' before and after learning (paper figure 8).

    Over the object's parent sets: H' before, after, and their difference."""
    report = read_lab(database_url, lambda lab: progress.entropy_report(
        lab, object_id=object_id, bins=bins))
    draw_entropy_report(report, output)
    typer.echo(f"wrote {output}")


@figure_app.command("graph")
def graph_figure(
    output: OutputOption,
    object_id: Annotated[str | None, typer.Option(
        "--object", metavar="OBJECT",
        help="only what this object allows (omit: object independent, figure 6)")] = None,
    database_url: DatabaseOption = None,
) -> None:
    """The Grasp Transition Graph, coloured by group (paper figure 6).

    Group A holds the hubs."""
    found = read_lab(database_url, lambda lab: graph.transition_graph(lab, object_id=object_id))
    draw_transition_graph(found, output)
    typer.echo(f"wrote {output}")


