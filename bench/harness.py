"""What every section shares: timers, peak memory, and the report of figures (table, JSON, PNG)."""

from __future__ import annotations

import gc
import json
import os
import platform
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class Figure:
    """One measured figure: ours against a baseline measured in the same run.

    ratio is baseline / ours for times (how many times faster we are) and ours / baseline for
    throughputs; `higher_is_better` says which way `ours` and `baseline` point.
    """

    section: str
    name: str
    ours: float
    baseline: float | None
    unit: str
    ratio: float | None
    target: float | None
    note: str = ""
    extrapolated: bool = False

    @property
    def met(self) -> bool | None:
        """Whether the ratio reaches the target (None without a target or a ratio)."""
        if self.target is None or self.ratio is None:
            return None
        return self.ratio >= self.target


def speedup(baseline: float, ours: float) -> float:
    """How many times less time ours takes."""
    return baseline / ours if ours > 0 else float("inf")


@dataclass
class Report:
    """Figures and raw series of one run, printed as a table and written as JSON and PNG."""

    quick: bool
    figures: list[Figure] = field(default_factory=list)
    series: dict[str, Any] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    #: Other work on the machine skews every figure: the load when the run began.
    load_average_at_start: tuple[float, float, float] = field(default_factory=os.getloadavg)

    def add(self, figure: Figure) -> None:
        """Record a figure and print it at once (a long run shows progress)."""
        self.figures.append(figure)
        print(_row(figure), flush=True)

    def skip(self, section: str, reason: str) -> None:
        """Record a section that did not run and why."""
        self.skipped[section] = reason
        print(f"  [{section}] not run: {reason}", flush=True)

    def table(self) -> str:
        """The figures as a fixed-width text table."""
        lines = [_HEADER, "-" * len(_HEADER)]
        lines += [_row(f) for f in self.figures]
        lines += [f"{section:<14} not run: {reason}" for section, reason in self.skipped.items()]
        return "\n".join(lines)

    def write(self, out: Path) -> list[Path]:
        """Write results.json, results.txt and results.png into `out`; return the paths."""
        out.mkdir(parents=True, exist_ok=True)
        document = {
            "format": "inhand-bench",
            "version": 1,
            "quick": self.quick,
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds"),
            "machine": machine() | {"load_average_at_start": self.load_average_at_start},
            "figures": [asdict(f) | {"met": f.met} for f in self.figures],
            "series": self.series,
            "skipped": self.skipped,
        }
        paths = [out / "results.json", out / "results.txt", out / "results.png"]
        paths[0].write_text(json.dumps(document, indent=2, default=_jsonable) + "\n")
        paths[1].write_text(self.table() + "\n")
        from bench.plot import plot  # matplotlib only when writing

        plot(self, paths[2])
        return paths


_HEADER = (f"{'section':<14} {'figure':<46} {'ours':>12} {'baseline':>12} {'unit':<8} "
           f"{'ratio':>9} {'target':>7} met")


def _row(f: Figure) -> str:
    baseline = "-" if f.baseline is None else _number(f.baseline)
    ratio = "-" if f.ratio is None else (
        f"{f.ratio:.1e}x" if f.ratio >= 1e4 else f"{f.ratio:,.1f}x")
    target = "-" if f.target is None else f"{f.target:g}x"
    met = {True: "yes", False: "NO", None: ""}[f.met]
    mark = " (extrapolated)" if f.extrapolated else ""
    return (f"{f.section:<14} {f.name:<46} {_number(f.ours):>12} {baseline:>12} {f.unit:<8} "
            f"{ratio:>9} {target:>7} {met}{mark}")


def _number(value: float) -> str:
    if value == 0 or 0.01 <= abs(value) < 1e6:
        return f"{value:,.3g}" if abs(value) < 100 else f"{value:,.0f}"
    return f"{value:.2e}"


def _jsonable(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON: {type(value).__name__}")


def machine() -> dict[str, object]:
    """The machine the figures ran on."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average_at_end": os.getloadavg(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }


def best_time(run: Callable[[], object], *, repeat: int, number: int = 1) -> float:
    """Seconds per call: the best of `repeat` rounds of `number` calls (the least disturbed
    by other load on the machine)."""
    gc.collect()
    best = float("inf")
    for _ in range(repeat):
        began = time.perf_counter()
        for _ in range(number):
            run()
        best = min(best, (time.perf_counter() - began) / number)
    return best


def peak_memory(run: Callable[[], object]) -> tuple[int, float, object]:
    """Peak bytes allocated while `run` runs (tracemalloc sees numpy's buffers), the seconds it
    took (tracing costs little on a few large numpy buffers), and its result."""
    gc.collect()
    tracemalloc.start()
    try:
        began = time.perf_counter()
        result = run()
        seconds = time.perf_counter() - began
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak, seconds, result


def megabytes(n_bytes: float) -> float:
    """Bytes as MB (10^6)."""
    return n_bytes / 1e6
