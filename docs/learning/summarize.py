"""The learning-science tables of docs/learning.md, from the `inhand experiment simulate --output`
files here.

    python docs/learning/summarize.py

Each NAME.json is one run (`docs/learning/runs.sh` lists them); NAME-plan-change.json reruns
random and expected-plan-change on the same populations after its tie-break was fixed, and
replaces the run's expected-plan-change row; NAME-ahead.json adds expected-plan-change-ahead the
same way (each rerun's random row must be the run's, number for number: the populations are the
same). Prints markdown: per run, plan regret after the budget
(paired difference against random +- standard error), plan agreement, the recordings to halve
the initial regret (seed-mean curve, and the median over seeds), and the stopping advice; the
overviews put the runs side by side.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from statistics import median
from typing import Any

from app.model.active.strategies import DEFAULT_QUEUE_STRATEGY

HERE = Path(__file__).parent


#: Reruns on a run's populations: file suffix and the strategy row each brings.
RERUNS = {"plan-change": "expected-plan-change", "ahead": "expected-plan-change-ahead"}


def load(name: str) -> dict[str, Any]:
    """A run's document with its reruns' rows merged in (`RERUNS`)."""
    document = json.loads((HERE / f"{name}.json").read_text())
    rows = document["summary"]["strategies"]
    for suffix, strategy in RERUNS.items():
        rerun = HERE / f"{name}-{suffix}.json"
        if not rerun.exists():
            continue
        fixed = json.loads(rerun.read_text())["summary"]["strategies"]
        same = all(math.isclose(fixed["random"][key], rows["random"][key], rel_tol=1e-9)
                   for key in ("plan_regret", "plan_agreement", "kl"))
        if not same:
            raise SystemExit(f"{rerun.name}: random differs from {name}.json's")
        rows[strategy] = fixed[strategy]
    return document


def _recordings(value: float | None) -> str:
    return "never" if value is None else f"{value:.0f}"


def _median_of_seeds(values: list[float | None]) -> str:
    """Median over seeds, a seed that never gets there counting as beyond the budget."""
    if sum(v is None for v in values) * 2 >= len(values):
        return "never"
    return f"{median(math.inf if v is None else v for v in values):.0f}"


def table(name: str) -> str:
    """One run's markdown table."""
    document = load(name)
    settings, summary = document["settings"], document["summary"]
    lines = [f"**{name}** ({settings['object']}, {settings['budget']} recordings, "
             f"{settings['seeds']} seeds, subject concentration "
             f"{settings['subject_concentration']:g}): plan regret before learning "
             f"{summary['initial_plan_regret']:.4f}, agreement "
             f"{summary['initial_plan_agreement']:.3f}", "",
             "| strategy | plan regret | vs random (+- s.e.) | agreement | to halve regret "
             "(mean curve / median seed) | KL | stop advice: at / agreement cost |",
             "|---|---|---|---|---|---|---|"]
    for strategy, row in summary["strategies"].items():
        stop = row["stopping"]
        lines.append(
            f"| {strategy} | {row['plan_regret']:.4f} | "
            f"{row['plan_regret_minus_reference']:+.4f} +- "
            f"{row['plan_regret_minus_reference_se']:.4f} | {row['plan_agreement']:.3f} | "
            f"{_recordings(row['recordings_to_half_regret'])} / "
            f"{_median_of_seeds(row['recordings_to_half_regret_by_seed'])} | "
            f"{row['kl']:.4f} | {stop['recordings_at_stop']:.0f} / "
            f"{stop['plan_agreement_cost']:+.3f} |")
    return "\n".join(lines)


#: Columns of the overview: the one-at-a-time strategies.
STRATEGIES = ("random", "entropy", "margin", "expected-kl", "expected-kl-path",
              "expected-plan-change", "expected-plan-change-ahead")


def overview(names: list[str]) -> str:
    """Two compact tables over runs: plan regret after the budget, paired against random
    (+- s.e.), and the recordings to halve the initial regret (median over seeds)."""
    head = "| run | budget | regret before | " + " | ".join(STRATEGIES) + " |"
    rule = "|---" * (3 + len(STRATEGIES)) + "|"
    regret, halve = [head, rule], [head.replace("regret before", "n_random / 2"), rule]
    for name in names:
        summary = load(name)["summary"]
        rows, budget = summary["strategies"], summary["budget"]
        cells = []
        for strategy in STRATEGIES:
            row = rows.get(strategy)
            if row is None:
                cells.append("")
            elif strategy == "random":
                cells.append(f"{row['plan_regret']:.4f}")
            else:
                cells.append(f"{row['plan_regret_minus_reference']:+.4f} +- "
                             f"{row['plan_regret_minus_reference_se']:.4f}")
        regret.append(f"| {name} | {budget} | {summary['initial_plan_regret']:.4f} | "
                      + " | ".join(cells) + " |")
        seeds = {strategy: _median_of_seeds(row["recordings_to_half_regret_by_seed"])
                 for strategy, row in rows.items()}
        random_half = seeds.get("random", "never")
        target = "never" if random_half == "never" else f"{float(random_half) / 2:.0f}"
        halve.append(f"| {name} | {budget} | {target} | "
                     + " | ".join(seeds.get(strategy, "") for strategy in STRATEGIES) + " |")
    return "\n".join(regret) + "\n\n" + "\n".join(halve)


#: The stopping rules the simulations score (`services.experiments.curve_summary`).
STOPPING_RULES = ("stopping", "stopping_window", "stopping_ahead")


def stopping(names: list[str], strategy: str, rule: str = "stopping") -> str:
    """A stopping rule under one strategy per run: where it first fires (mean over seeds), the
    recordings that saves against the budget, and the plan agreement and regret it costs."""
    lines = [f"{strategy}, {rule}:", "",
             "| run | budget | stop at | saved | agreement cost | regret cost |",
             "|---|---|---|---|---|---|"]
    for name in names:
        summary = load(name)["summary"]
        stop = summary["strategies"].get(strategy, {}).get(rule)
        if stop is None:  # not run, or run before the rule was scored
            continue
        lines.append(f"| {name} | {summary['budget']} | {stop['recordings_at_stop']:.0f} | "
                     f"{stop['recordings_saved']:.0f} | {stop['plan_agreement_cost']:+.3f} | "
                     f"{stop['plan_regret_cost']:+.4f} |")
    return "\n".join(lines) if len(lines) > 4 else ""


#: The runs on each object (the issue's targets first: the ball and the median object, phone).
OBJECT_RUNS = ("ball", "phone", "key", "mug_handle", "mug_body", "pen", "ladle", "book", "bottle")

#: The default population and the two others (subjects sharing one habit; each their own).
POPULATION_RUNS = ("ball", "ball-shared-habit", "ball-own-habits", "phone", "phone-shared-habit",
                   "phone-own-habits")

#: Runs shown with their own table.
OTHER_RUNS = ("ball-ahead-1000", "batch-ball", "batch-phone", "campaign")


def main() -> None:
    """Print the overviews of the object and population runs, then the other runs' tables."""
    present = {p.stem for p in HERE.glob("*.json")}
    print(overview([name for name in OBJECT_RUNS if name in present]), end="\n\n")
    print(overview([name for name in POPULATION_RUNS if name in present]), end="\n\n")
    for strategy in dict.fromkeys(("expected-plan-change", DEFAULT_QUEUE_STRATEGY)):
        for rule in STOPPING_RULES:
            found = stopping([name for name in OBJECT_RUNS if name in present], strategy, rule)
            if found:
                print(found, end="\n\n")
    for name in OTHER_RUNS:
        if name in present:
            print(table(name), end="\n\n")


if __name__ == "__main__":
    main()
