"""`inhand figure entropy|graph`: the Progress page's figures as PNG files, from the lab's
database (the same services as GET /progress/entropy and GET /graph)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from app.cli.common import DatabaseOption, open_lab, user_errors
from app.services import graph, progress
from app.services.graph import TransitionGraphPublic
from app.services.progress import EntropyReportPublic

figure_app = typer.Typer(help="Save the Progress page's figures as PNG.", no_args_is_help=True)

ObjectOption = Annotated[str, typer.Option("--object", help="object id, e.g. ball")]
OutputOption = Annotated[Path, typer.Option("--output", "-o", help="PNG file to write")]
BEFORE, AFTER, DELTA = "#3f6fd8", "#e0a526", "#c8362d"
GROUP_COLOURS = {"A": "#c8362d", "B": "#3f6fd8", "C": "#2e9d5b", "D": "#8e5cc2", "E": "#d28a1e",
                 "F": "#4aa3b5", "": "#9aa3ad"}


def _save(figure: Figure, output: Path) -> None:
    output.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.savefig(output, dpi=150)


def draw_entropy_report(report: EntropyReportPublic, output: Path) -> None:
    """Fig. 8: histograms of H' over parent sets before and after learning, and of Delta."""
    edges = np.array(report.initial.edges)
    figure = Figure(figsize=(11, 4), layout="constrained")
    before_after, difference = figure.subplots(1, 2)
    centres = (edges[:-1] + edges[1:]) / 2
    width = np.diff(edges) * 0.42
    before_after.bar(centres - width / 2, report.initial.counts, width, color=BEFORE,
                     label="before learning")
    before_after.bar(centres + width / 2, report.learned.counts, width, color=AFTER,
                     label="after learning")
    before_after.set(xlabel="normalised entropy H' (eq. 19)", ylabel="parent sets", xlim=(0, 1),
                     title=f"{report.object}: {report.parent_sets} parent sets")
    before_after.legend(loc="upper left")
    delta_edges = np.array(report.difference.edges)
    difference.bar((delta_edges[:-1] + delta_edges[1:]) / 2, report.difference.counts,
                   np.diff(delta_edges) * 0.85, color=DELTA)
    difference.set(xlabel="Delta = H' before - H' after", ylabel="parent sets",
                   title=f"{report.changed} changed through learning, {report.increased} gained "
                         "entropy")
    _save(figure, output)


def draw_transition_graph(graph: TransitionGraphPublic, output: Path) -> None:
    """Fig. 6: the Grasp Transition Graph, its nodes coloured by group (A: the hubs), solid
    edges where either direction is easy, dashed where both are complex."""
    figure = Figure(figsize=(8, 8), layout="constrained")
    axes = figure.add_subplot()
    where = {n.id: (n.x, 1 - n.y) for n in graph.nodes}
    for edge in graph.edges:
        (x1, y1), (x2, y2) = where[edge.first], where[edge.second]
        easy = "easy" in (edge.forward, edge.backward)
        axes.plot([x1, x2], [y1, y2], color="#7b8794", alpha=0.35 if easy else 0.2,
                  linestyle="-" if easy else (0, (3, 3)), linewidth=0.8, zorder=1)
    for node in graph.nodes:
        x, y = where[node.id]
        axes.scatter([x], [y], s=260, color=GROUP_COLOURS.get(node.group, "#666"),
                     edgecolors="white", zorder=2)
        axes.text(x, y, str(node.id), ha="center", va="center", fontsize=7, color="white",
                  fontweight="bold", zorder=3)
    for label in graph.groups:
        axes.scatter([], [], s=80, color=GROUP_COLOURS.get(label, "#666"),
                     label=f"group {label}" + (" (hubs)" if label == "A" and graph.hubs else ""))
    axes.legend(loc="upper right", frameon=False)
    axes.set(xlim=(-0.02, 1.02), ylim=(-0.02, 1.02), aspect="equal",
             title=f"Grasp transition graph{' for ' + graph.object if graph.object else ''}")
    axes.set_axis_off()
    _save(figure, output)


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
