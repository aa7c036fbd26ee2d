"""The PNG of a run: scaling curves of the policy build and the ratios against their targets."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

if TYPE_CHECKING:
    from bench.harness import Report


def plot(report: Report, path: Path) -> None:
    """Write time and memory against M per N, and every ratio with its target, to `path`."""
    figure, (time_axis, memory_axis, ratio_axis) = plt.subplots(1, 3, figsize=(18, 5.5))
    rows = report.series.get("scaling", [])
    for n_grasps in sorted({r["n_grasps"] for r in rows}):
        mine = sorted((r for r in rows if r["n_grasps"] == n_grasps),
                      key=lambda r: r["n_objects"])
        objects = [r["n_objects"] for r in mine]
        line, = time_axis.plot(objects, [r["lab_seconds"] for r in mine], "o-",
                               label=f"lab model, N={n_grasps}")
        colour = line.get_color()
        dense = [r for r in mine if r["dense_seconds"] is not None]
        time_axis.plot([r["n_objects"] for r in dense], [r["dense_seconds"] for r in dense],
                       "s:", color=colour, label=f"dense q0, N={n_grasps}")
        time_axis.plot(objects, [r["baseline_seconds"] for r in mine], "x--", color=colour,
                       alpha=0.5, label=f"enumeration (extrapolated), N={n_grasps}")
        memory_axis.plot(objects, [r["lab_peak_mb"] for r in mine], "o-", color=colour,
                         label=f"lab model peak, N={n_grasps}")
        memory_axis.plot(objects, [r["lab_resident_mb"] for r in mine], "^-", color=colour,
                         alpha=0.6, label=f"lab model kept, N={n_grasps}")
        memory_axis.plot([r["n_objects"] for r in dense], [r["dense_peak_mb"] for r in dense],
                         "s:", color=colour, label=f"dense q0 peak, N={n_grasps}")
        memory_axis.plot(objects, [r["dense_q_mb"] for r in mine], "--", color=colour,
                         alpha=0.4, label=f"one dense float64 q, N={n_grasps}")
    for axis, label in ((time_axis, "seconds"), (memory_axis, "MB")):
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel("objects M")
        axis.set_ylabel(label)
        axis.grid(True, which="both", alpha=0.3)
        if rows:
            axis.legend(fontsize=6)
    time_axis.set_title("policy build time")
    memory_axis.set_title("policy build memory")
    targeted = [f for f in report.figures if f.ratio is not None and f.target is not None]
    names = [f"{f.section}: {f.name}" for f in targeted]
    ratio_axis.barh(names, [f.ratio for f in targeted],
                    color=["tab:green" if f.met else "tab:red" for f in targeted])
    ratio_axis.scatter([f.target for f in targeted], names, marker="|", s=400, color="black",
                       label="target", zorder=3)
    ratio_axis.set_xscale("log")
    ratio_axis.set_title("ratio against the same run's baseline")
    ratio_axis.tick_params(axis="y", labelsize=6)
    ratio_axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
