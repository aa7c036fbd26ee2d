"""The stopping table of docs/stopping.md, from the `inhand experiment simulate --output` files
here.

    python docs/stopping/summarize.py [--window W] [--most-changed F]

Each NAME.json is one run of the queue's default strategy (`docs/stopping/runs.sh`). Per run:
where each rule first fires (mean over seeds), what that saves against the budget and costs in
plan agreement (agreement at the budget minus at the stop); the rules are the settled-plans rule
(`app/model/active/stopping.py`: fewer than F of the plans changed over the last W recordings) read
from the per-seed curves, the earlier one-recording rule (plan changes below 0.05), a fixed stop
after 70 % of the budget, and a clairvoyant stop by 70 % (each seed at its best checkpoint with
hindsight: what no rule saving 30 % can beat).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
STRATEGY = "expected-plan-change-ahead"
RUNS = ("book", "ball", "key", "bottle", "mug_body", "mug_handle", "phone", "pen", "ladle",
        "ball-shared-habit", "ball-own-habits", "ball-far", "mug_body-shared-habit",
        "mug_body-own-habits", "mug_body-far")


def settled(document: dict[str, Any], window: int, most_changed: float) -> tuple[float, float]:
    """Mean recordings at the stop and agreement cost of the settled-plans rule."""
    curves = document["curves"]
    x = curves["demonstrations"]
    seeds = curves[STRATEGY]["by_seed"]
    stops, costs = [], []
    for changed, agreement in zip(seeds[f"changed_plans_{window}"], seeds["plan_agreement"],
                                  strict=True):
        fires = [c for c, value in enumerate(changed) if value is not None
                 and value < most_changed]
        c = fires[0] if fires else len(x) - 1
        stops.append(x[c])
        costs.append(agreement[-1] - agreement[c])
    return sum(stops) / len(stops), sum(costs) / len(costs)


def clairvoyant(document: dict[str, Any]) -> float:
    """The least mean agreement cost of stopping by 70 % of the budget, each seed stopping at
    its own best checkpoint with hindsight: what no rule saving 30 % can beat."""
    x = document["curves"]["demonstrations"]
    last = max(c for c, value in enumerate(x) if value <= 0.7 * x[-1])
    costs = [agreement[-1] - max(agreement[:last + 1])
             for agreement in document["curves"][STRATEGY]["by_seed"]["plan_agreement"]]
    return sum(costs) / len(costs)


def table(window: int, most_changed: float) -> str:
    lines = [f"| run | budget | settled plans ({most_changed:.0%} over {window}): stop at | "
             "saved | agreement cost | one-recording rule: stop at | cost | fixed 70 %: cost | "
             "clairvoyant by 70 %: cost | agreement at the budget |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    met = 0
    for name in RUNS:
        path = HERE / f"{name}.json"
        if not path.exists():
            continue
        document = json.loads(path.read_text())
        budget = document["settings"]["budget"]
        stop, cost = settled(document, window, most_changed)
        row = document["summary"]["strategies"][STRATEGY]
        early = row["stopping"]
        fixed = row["stopping_settled"]["fixed_70_agreement_cost"]
        target = budget - stop >= 0.3 * budget and cost <= 0.01
        met += target and "-" not in name
        lines.append(f"| {name} | {budget} | {stop:.0f} | {(budget - stop) / budget:.0%} | "
                     f"{cost:+.3f}{' (met)' if target else ''} | "
                     f"{early['recordings_at_stop']:.0f} | {early['plan_agreement_cost']:+.3f} | "
                     f"{fixed:+.3f} | {clairvoyant(document):+.3f} | "
                     f"{row['plan_agreement']:.3f} |")
    lines.append("")
    lines.append(f"Objects (default population) meeting both targets: {met}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--window", type=int, default=200)
    parser.add_argument("--most-changed", type=float, default=0.01)
    options = parser.parse_args()
    print(table(options.window, options.most_changed))


if __name__ == "__main__":
    main()
