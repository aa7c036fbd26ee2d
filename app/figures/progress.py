"""The Progress page's figures from the API's answers.

The entropy histograms of Fig. 8 (GET /progress/entropy) and the Grasp Transition Graph of Fig. 6
(GET /graph).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from app.figures import save_png
from app.services.active.progress import EntropyReportPublic
from app.services.graph import TransitionGraphPublic

BEFORE, AFTER, DELTA = "#3f6fd8", "#e0a526", "#c8362d"
GROUP_COLOURS = {"A": "#c8362d", "B": "#3f6fd8", "C": "#2e9d5b", "D": "#8e5cc2", "E": "#d28a1e",
                 "F": "#4aa3b5", "": "#9aa3ad"}


def draw_entropy_report(report: EntropyReportPublic, path: Path) -> None:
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
    save_png(figure, path)


def draw_transition_graph(graph: TransitionGraphPublic, path: Path) -> None:
    """Fig. 6: the Grasp Transition Graph, nodes coloured by group, edges styled by class.

    Nodes coloured by group (A: the hubs), solid edges where either direction is easy, dashed where
    both are complex.
    """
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
    save_png(figure, path)
