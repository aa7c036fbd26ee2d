"""PNG figures drawn with matplotlib (Agg): the Grasp Transition Graph (paper Fig. 6)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from app.model.graph import GraphEdge, GraspGroups  # noqa: E402
from app.model.taxonomy import TransitionClass  # noqa: E402

_GROUP_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _layout(groups: GraspGroups) -> dict[int, tuple[float, float]]:
    """Hubs on an inner circle, each other group clustered on its own arc of an outer ring."""
    positions: dict[int, tuple[float, float]] = {}
    for k, grasp in enumerate(groups.hubs):
        angle = 2 * math.pi * k / max(len(groups.hubs), 1)
        positions[grasp] = (0.9 * math.cos(angle), 0.9 * math.sin(angle))
    n_groups = max(len(groups.groups), 1)
    for g, members in enumerate(groups.groups):
        centre = 2 * math.pi * g / n_groups
        spread = 2 * math.pi / n_groups * 0.8
        for k, grasp in enumerate(members):
            angle = centre + spread * ((k + 0.5) / len(members) - 0.5)
            positions[grasp] = (2.2 * math.cos(angle), 2.2 * math.sin(angle))
    return positions


def draw_transition_graph(
    groups: GraspGroups, edges: tuple[GraphEdge, ...], names: dict[int, str], path: Path
) -> Path:
    """Draw the graph: node colour by group, solid edges where either direction is easy."""
    positions = _layout(groups)
    figure, axes = plt.subplots(figsize=(9, 9), dpi=110)
    for edge in edges:
        easy = TransitionClass.EASY in (edge.forward, edge.backward)
        (x0, y0), (x1, y1) = positions[edge.first], positions[edge.second]
        axes.plot([x0, x1], [y0, y1], color="#555" if easy else "#bbb",
                  linewidth=0.9 if easy else 0.5, linestyle="-" if easy else ":", zorder=1)
    labelled = [("hubs (group A)", groups.hubs)] + [
        (f"group {chr(ord('B') + k)}", members) for k, members in enumerate(groups.groups)]
    for k, (label, members) in enumerate(labelled):
        xs = [positions[g][0] for g in members]
        ys = [positions[g][1] for g in members]
        axes.scatter(xs, ys, s=420, color=_GROUP_COLOURS[k % len(_GROUP_COLOURS)], zorder=2,
                     label=f"{label}: {', '.join(map(str, members))}")
        for grasp in members:
            axes.annotate(str(grasp), positions[grasp], ha="center", va="center", color="white",
                          fontsize=9, fontweight="bold", zorder=3)
    axes.set_title("Grasp Transition Graph (object independent): solid = easy either way, "
                   "dotted = complex", fontsize=10)
    axes.legend(loc="lower center", bbox_to_anchor=(0.5, -0.16), fontsize=8, frameon=False,
                markerscale=0.4)
    axes.set_aspect("equal")
    axes.axis("off")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path
