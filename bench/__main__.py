"""`python -m bench [--quick] [--out DIR] [--only SECTION ...]`: run, print the table, write
results.json, results.txt and results.png."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path

from bench import glove, http, learning, planning, policy_build
from bench.harness import Report

#: Sections in run order: name -> runner(report, quick=...).
SECTIONS: dict[str, Callable[..., None]] = {
    "policy": policy_build.run,
    "planning": planning.run,
    "http": http.run,
    "learning": learning.run,
    "ingest": learning.run_ingest,
    "glove": glove.run,
}
#: What a run without --only runs: "ingest" (the write figures alone) is part of "learning".
DEFAULT_SECTIONS = [name for name in SECTIONS if name != "ingest"]
DEFAULT_OUT = Path(__file__).resolve().parent / "results"


def main(argv: list[str] | None = None) -> int:
    """Run the chosen sections; exit 0 when every one ran and every assert held."""
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="a short run (< 2 minutes)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"directory for the results (default {DEFAULT_OUT})")
    parser.add_argument("--only", nargs="+", choices=list(SECTIONS), default=DEFAULT_SECTIONS,
                        help="run only these sections")
    args = parser.parse_args(argv)
    report = Report(quick=args.quick)
    began = time.perf_counter()
    for name in args.only:
        print(f"== {name} ==", flush=True)
        SECTIONS[name](report, quick=args.quick)
    print()
    print(report.table())
    load_now = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    load_then = ", ".join(f"{x:.1f}" for x in report.load_average_at_start)
    print(f"{os.cpu_count()} cores; load average at start {load_then}, at end {load_now} "
          "(other work on the machine skews every figure)")
    for path in report.write(args.out):
        print(f"wrote {path}")
    print(f"total {time.perf_counter() - began:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
