"""The experiments' figures: learning curves, and the ball experiment's Figs. 8 and 9.

Learning curves of `inhand experiment simulate`, the ball experiment's entropy changes (paper Fig.
8) and changed plans (Fig. 9) drawn from its JSON document.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from app.figures import save_png
from app.model.experiments.simulation import LearningCurves
from app.services.experiments import METRICS

_DPI = 110


def draw_learning_curves(curves: LearningCurves, title: str, path: Path) -> None:
    """The learning curves (`METRICS`), seed mean and 10-90 % band."""
    figure = Figure(figsize=(12, 11), layout="constrained")
    axes = figure.subplots(3, 2, sharex=True)
    x = curves.demonstrations
    for axis, (metric, label) in zip(axes.flat, METRICS.items(), strict=False):
        for s, name in enumerate(curves.strategies):
            values = getattr(curves, metric)[s]
            line, = axis.plot(x, values.mean(axis=0), label=name)
            axis.fill_between(x, np.quantile(values, 0.1, axis=0), np.quantile(values, 0.9, axis=0),
                              color=line.get_color(), alpha=0.15, linewidth=0)
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    for axis in axes[2]:
        axis.set_xlabel("recordings")
    axes[0, 0].legend()
    figure.suptitle(f"Active learning against simulated subjects ({title}); band: 10-90 % of seeds")
    save_png(figure, path, _DPI)


def draw_entropy_changes(document: dict[str, Any], path: Path) -> None:
    """Fig. 8: H' before and after learning, and their difference, for every modified parent set.

    Before (blue), after (yellow) and the difference (red) for every modified parent set of a ball-
    experiment document, and the histogram of the differences.
    """
    modified = sorted((c for c in document["parent_sets"] if c["observations"] > 0),
                      key=lambda c: (-c["normalized_before"], c["start"], c["goal"]))
    x = np.arange(len(modified))
    figure = Figure(figsize=(max(10, len(modified) * 0.18), 8), layout="constrained")
    bars, histogram = figure.subplots(2, 1, gridspec_kw={"height_ratios": [2, 1]})
    bars.bar(x - 0.2, [c["normalized_before"] for c in modified], 0.4, color="tab:blue",
             label="before learning")
    bars.bar(x + 0.2, [c["normalized_after"] for c in modified], 0.4, color="gold",
             label="after learning")
    delta = np.array([c["delta"] for c in modified])
    twin = bars.twinx()
    twin.bar(x, delta, 0.25, color="tab:red", label="Delta = before - after")
    twin.axhline(0, color="tab:red", linewidth=0.5)
    twin.set_ylabel("Delta H'", color="tab:red")
    lowest = min((c["normalized_after"] for c in modified), default=0.0)
    bars.set_ylim(max(0.0, lowest - 0.05), 1.0)
    bars.set_ylabel("normalised entropy H' (eq. 19)")
    bars.set_xticks(x, [f"{c['start']}>{c['goal']}{'*' if c['queried'] else ''}"
                        for c in modified], rotation=90, fontsize=6)
    bars.set_xlabel("parent set start>goal (* queried)")
    handles = bars.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    bars.legend(handles=handles, loc="lower left", fontsize=8)
    summary = document["summary"]
    bars.set_title(f"{document['object']}: entropy of every modified parent set before and after "
                   f"{len(document['recordings'])} recordings ({summary['modified']} modified, "
                   f"{summary['increased']} gained entropy)")
    histogram.hist(delta, bins=30, color="tab:red")
    histogram.axvline(0, color="black", linewidth=0.8)
    histogram.set_xlabel("Delta H' = before - after (< 0: entropy grew)")
    histogram.set_ylabel("parent sets")
    save_png(figure, path, _DPI)


def draw_plan_changes(document: dict[str, Any], path: Path, limit: int = 8) -> None:
    """Fig. 9: best sequences before and after learning, for the plans that changed.

    Largest change of probability first.
    """
    changes = document["plan_changes"]
    shown = sorted(changes, key=lambda c: -abs(c["after"]["policy_probability"]
                                              - c["before"]["policy_probability"]))[:limit]
    rows = max(1, len(shown))
    longest = max((len(c[side]["grasps"]) for c in shown for side in ("before", "after")),
                  default=2)
    width = 2.1 + 1.8 * longest + 0.2
    figure = Figure(figsize=(width, 1.2 + 1.3 * rows), layout="constrained")
    axis = figure.add_subplot()
    axis.set_axis_off()
    axis.set_xlim(0, width)
    axis.set_ylim(-1.3 * rows, 0.6)
    if not shown:
        axis.text(0.2, 0, "no best plan changed", fontsize=12)
    for row, change in enumerate(shown):
        top = -1.3 * row
        for offset, label, colour in ((0.0, "before", "tab:blue"), (-0.55, "after", "goldenrod")):
            plan = change[label]
            axis.text(0.0, top + offset, f"{label} (q={plan['policy_probability']:.3f})",
                      fontsize=8, va="center")
            for position, (grasp, name) in enumerate(zip(plan["grasps"], plan["names"])):
                axis.text(2.1 + position * 1.8, top + offset, f"{grasp} {name}",
                          fontsize=7, va="center", ha="left",
                          bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": colour})
                if position:
                    axis.annotate("", xy=(2.1 + position * 1.8, top + offset),
                                  xytext=(2.1 + position * 1.8 - 0.45, top + offset),
                                  arrowprops={"arrowstyle": "->", "color": colour})
    axis.set_title(f"{document['object']}: best sequences whose generation changed with "
                   f"learning ({len(shown)} of {len(changes)}, largest change first)")
    save_png(figure, path, _DPI)
