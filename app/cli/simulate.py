"""`inhand simulate`, `inhand experiment paper-ball` and `inhand experiment plan-orders`: the
active-learning loop measured against simulated subjects, the paper's ball experiment (IV), on
the seed model, and how the plan orders compare on a lab."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.progress import Progress

from app.cli.common import DatabaseOption, JsonOption, open_lab, print_json, user_errors
from app.cli.model_commands import PolicyChoice, PolicyOption
from app.model.experiment import PAPER_POPULATION, PAPER_SUBJECTS, PaperBallResult
from app.model.experiment import paper_ball_experiment as run_paper_ball
from app.model.lab import LabModel, build_lab_model
from app.model.mdp import DEFAULT_HORIZON
from app.model.plan_orders import compare_plan_orders
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.model.simulation import LearningCurves, PopulationSettings, run_learning_loop
from app.model.strategies import PAPER_BATCH, STRATEGY_NAMES, strategy
from app.model.taxonomy import (
    PAPER_CLASS_PROBABILITIES,
    feasibility_matrix,
    grasp_id,
)
from app.seed import SeedData, load_seed
from app.services.planning import policy_model

#: Strategies compared when none is named.
DEFAULT_STRATEGIES = ("entropy", "random", "expected-kl", "expected-kl-path", "batch-entropy")

_DEFAULT_POPULATION = PopulationSettings()

_METRICS = {
    "kl": "mean KL(target || learned), nats",
    "plan_agreement": "best plan = target's (fraction)",
    "normalized_entropy": "mean normalised entropy H'",
    "best_gain": "expected gain of best next query, nats",
}


def seed_model() -> tuple[SeedData, LabModel]:
    """The seed data and its model with the default hyperparameters (D = 5, easy 0.8 /
    complex 0.2 / impossible 0, h_i = 30)."""
    seed = load_seed()
    n_grasps = len(seed.grasps)
    model = build_lab_model(
        transition_p=seed.object_classes.probabilities(PAPER_CLASS_PROBABILITIES),
        feasible=feasibility_matrix(seed.objects, n_grasps),
        horizon=DEFAULT_HORIZON,
        prior_strength=DEFAULT_PRIOR_STRENGTH,
    )
    return seed, model


def _object_index(seed: SeedData, object_id: str) -> int:
    """The index of the object, or exit 2 naming the allowed ids."""
    ids = [o.id for o in seed.objects]
    if object_id not in ids:
        typer.echo(f"error: object: unknown object {object_id!r}; allowed: {', '.join(ids)}",
                   err=True)
        raise typer.Exit(2)
    return ids.index(object_id)


def simulate(
    object_id: Annotated[str, typer.Option("--object", help="Object id.")] = "ball",
    strategies: Annotated[list[str] | None, typer.Option(
        "--strategy", help=f"Query strategy, repeatable: {', '.join(STRATEGY_NAMES)} "
        f"[default: {', '.join(DEFAULT_STRATEGIES)}]", show_default=False)] = None,
    budget: Annotated[int, typer.Option(help="Recordings per run.", min=1)] = 200,
    subjects: Annotated[int, typer.Option(help="Simulated subjects.", min=1)] = 5,
    seeds: Annotated[int, typer.Option(help="Simulated populations (spread).", min=1)] = 10,
    batch: Annotated[int, typer.Option(help="Queries per batch of batch-* strategies.",
                                       min=1)] = PAPER_BATCH,
    checkpoint_every: Annotated[int, typer.Option(help="Recordings between scores.",
                                                  min=1)] = 10,
    concentration: Annotated[float, typer.Option(
        help="Dirichlet concentration of the shared habits around q0 (lower: further).",
        min=1e-6)] = _DEFAULT_POPULATION.concentration,
    subject_concentration: Annotated[float, typer.Option(
        help="Dirichlet concentration of each subject around the shared habits.",
        min=1e-6)] = _DEFAULT_POPULATION.subject_concentration,
    novel_fraction: Annotated[float, typer.Option(
        help="Fraction of parent sets where humans use a move the expert called impossible.",
        min=0.0, max=1.0)] = _DEFAULT_POPULATION.novel_fraction,
    random_seed: Annotated[int, typer.Option("--random-seed", help="Seed of everything.")] = 0,
    json_file: Annotated[Path | None, typer.Option("--json", help="Write the curves as JSON.",
                                                   dir_okay=False)] = None,
    png_file: Annotated[Path | None, typer.Option("--png", help="Draw the curves as PNG.",
                                                  dir_okay=False)] = None,
) -> None:
    """Run the active-learning loop against simulated subjects and compare query strategies."""
    names = list(strategies or DEFAULT_STRATEGIES)
    for name in names:
        if name not in STRATEGY_NAMES:
            typer.echo(f"error: strategy: unknown strategy {name!r}; allowed: "
                       f"{', '.join(STRATEGY_NAMES)}", err=True)
            raise typer.Exit(2)
    seed, model = seed_model()
    object_index = _object_index(seed, object_id)
    population = PopulationSettings(concentration=concentration,
                                    subject_concentration=subject_concentration,
                                    novel_fraction=novel_fraction)
    with Progress(transient=True) as progress:
        task = progress.add_task("recordings", total=len(names) * seeds * budget)
        curves = run_learning_loop(
            model, object_index=object_index, strategies=[strategy(n, batch) for n in names],
            budget=budget, subjects=subjects, seeds=seeds, rng=np.random.default_rng(random_seed),
            population=population, checkpoint_every=checkpoint_every,
            progress=lambda done, _total: progress.update(task, completed=done),
        )
    summary = curve_summary(curves)
    _print_summary(object_id, curves, summary)
    if json_file is not None:
        settings = {"object": object_id, "budget": budget, "subjects": subjects, "seeds": seeds,
                    "batch": batch, "random_seed": random_seed, "horizon": model.horizon,
                    "prior_strength": DEFAULT_PRIOR_STRENGTH, "concentration": concentration,
                    "subject_concentration": subject_concentration,
                    "novel_fraction": novel_fraction}
        json_file.write_text(json.dumps(
            {"settings": settings, "summary": summary, "curves": curve_table(curves)}, indent=2))
        typer.echo(f"wrote {json_file}")
    if png_file is not None:
        draw_curves(curves, f"{object_id}: {subjects} subjects, {seeds} seeds", png_file)
        typer.echo(f"wrote {png_file}")


def curve_table(curves: LearningCurves) -> dict[str, Any]:
    """Per strategy and metric: mean, standard deviation and 10-90 % range across seeds."""
    table: dict[str, Any] = {"demonstrations": curves.demonstrations.tolist()}
    for s, name in enumerate(curves.strategies):
        table[name] = {
            metric: {
                "mean": getattr(curves, metric)[s].mean(axis=0).tolist(),
                "std": getattr(curves, metric)[s].std(axis=0).tolist(),
                "p10": np.quantile(getattr(curves, metric)[s], 0.1, axis=0).tolist(),
                "p90": np.quantile(getattr(curves, metric)[s], 0.9, axis=0).tolist(),
            }
            for metric in _METRICS
        }
    return table


def curve_summary(curves: LearningCurves) -> dict[str, Any]:
    """Final scores per strategy and the recordings each needs to reach the KL that the
    random baseline (or the first strategy) reaches with the whole budget."""
    reference = "random" if "random" in curves.strategies else curves.strategies[0]
    target_kl = float(curves.kl[curves.strategies.index(reference)].mean(axis=0)[-1])
    needed = curves.demonstrations_to_reach(target_kl)
    budget = int(curves.demonstrations[-1])
    rows = {}
    for s, name in enumerate(curves.strategies):
        final = curves.kl[s, :, -1]
        # Paired over seeds: the same populations face every strategy.
        difference = final - curves.kl[curves.strategies.index(reference), :, -1]
        rows[name] = {
            "kl": float(final.mean()),
            "kl_std": float(final.std()),
            "kl_minus_reference": float(difference.mean()),
            "kl_minus_reference_se": float(difference.std(ddof=1) / np.sqrt(len(difference)))
            if len(difference) > 1 else 0.0,
            "plan_agreement": float(curves.plan_agreement[s, :, -1].mean()),
            "normalized_entropy": float(curves.normalized_entropy[s, :, -1].mean()),
            "best_gain": float(curves.best_gain[s, :, -1].mean()),
            "recordings_to_reference_kl": needed[name],
            "recordings_saved": None if needed[name] is None else budget - needed[name],
        }
    return {"reference": reference, "reference_kl": target_kl, "budget": budget,
            "initial_kl": float(curves.kl[:, :, 0].mean()), "strategies": rows}


def _print_summary(object_id: str, curves: LearningCurves, summary: dict[str, Any]) -> None:
    """Print one line per strategy."""
    typer.echo(f"{object_id}: KL(target || prior) = {summary['initial_kl']:.4f}; "
               f"{summary['reference']} reaches {summary['reference_kl']:.4f} "
               f"after {summary['budget']} recordings")
    typer.echo(f"{'strategy':<22} {'KL':>8} {'+-sd':>7} {'vs ref':>8} {'+-se':>7} "
               f"{'plans':>6} {'H_norm':>7} {'to ref':>7} {'saved':>6}")
    for name, row in summary["strategies"].items():
        needed = row["recordings_to_reference_kl"]
        saved = row["recordings_saved"]
        typer.echo(
            f"{name:<22} {row['kl']:>8.4f} {row['kl_std']:>7.4f} "
            f"{row['kl_minus_reference']:>+8.4f} {row['kl_minus_reference_se']:>7.4f} "
            f"{row['plan_agreement']:>6.3f} {row['normalized_entropy']:>7.4f} "
            f"{'-' if needed is None else f'{needed:.0f}':>7} "
            f"{'-' if saved is None else f'{saved:+.0f}':>6}")


def draw_curves(curves: LearningCurves, title: str, path: Path) -> None:
    """Draw the four learning curves, seed mean and 10-90 % band, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    figure, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    x = curves.demonstrations
    for axis, (metric, label) in zip(axes.flat, _METRICS.items(), strict=True):
        for s, name in enumerate(curves.strategies):
            values = getattr(curves, metric)[s]
            line, = axis.plot(x, values.mean(axis=0), label=name)
            axis.fill_between(x, np.quantile(values, 0.1, axis=0), np.quantile(values, 0.9, axis=0),
                              color=line.get_color(), alpha=0.15, linewidth=0)
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("recordings")
    axes[0, 0].legend()
    figure.suptitle(f"Active learning against simulated subjects ({title}); band: 10-90 % of seeds")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


experiment_app = typer.Typer(help="Reproduce the paper's experiments.", no_args_is_help=True)


@experiment_app.command("paper-ball")
def paper_ball(
    output: Annotated[Path, typer.Option("-o", "--output", help="Directory for PNG and JSON.",
                                         file_okay=False)] = Path("paper-ball"),
    object_id: Annotated[str, typer.Option("--object", help="Object id.")] = "ball",
    random_seed: Annotated[int, typer.Option("--random-seed", help="Seed of the subjects.")] = 0,
) -> None:
    """The paper's experiment (IV): h_i = 30, the 20 highest-entropy parent sets, 5 simulated
    subjects; Fig. 8 (entropy before/after) and Fig. 9 (plans that changed)."""
    seed, model = seed_model()
    object_index = _object_index(seed, object_id)
    result = run_paper_ball(model, object_index, np.random.default_rng(random_seed))
    names = {g.id: g.name for g in seed.grasps}
    output.mkdir(parents=True, exist_ok=True)
    document = paper_ball_json(result, object_id, names, random_seed)
    (output / "paper_ball.json").write_text(json.dumps(document, indent=2))
    draw_entropy_changes(result, object_id, output / "fig8_entropy.png")
    draw_plan_changes(result, object_id, names, output / "fig9_plans.png")
    modified = result.modified
    typer.echo(f"{object_id}: {len(result.queried)} parent sets x {PAPER_SUBJECTS} subjects = "
               f"{len(result.recordings)} recordings; {len(modified)} parent sets modified")
    typer.echo(f"entropy decreased for {sum(c.delta > 0 for c in modified)}, increased for "
               f"{len(result.gained)} {result.gained_reasons() or ''}; mean Delta H' = "
               f"{np.mean([c.delta for c in modified]):+.4f}")
    typer.echo(f"{len(result.plan_changes)} best plans changed")
    for change in result.plan_changes[:5]:
        typer.echo(f"  {_chain(change.before.grasps)}  ->  {_chain(change.after.grasps)}")
    typer.echo(f"wrote {output / 'paper_ball.json'}, {output / 'fig8_entropy.png'}, "
               f"{output / 'fig9_plans.png'}")


@experiment_app.command("plan-orders")
def plan_orders(
    policy: PolicyOption = PolicyChoice.initial,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """How often each plan order's first sequence is the surest one (II-D), over every (object,
    start, goal) with a plan in the lab."""
    _, cache = open_lab(database_url)
    with user_errors():
        model, which = policy_model(cache.current(), policy.value)
    comparisons = compare_plan_orders(model, which)
    if as_json:
        print_json(comparisons)
        return
    typer.echo(f"{comparisons[0].triples} (object, start, goal) with a plan, {policy.value} "
               "policy; first sequence vs the surest within the horizon:")
    typer.echo(f"{'order':<11} {'surest':>7} {'median':>7} {'worst':>7} {'moves':>6} "
               f"{'= policy':>8}")
    for c in comparisons:
        typer.echo(f"{c.order:<11} {c.surest:>7.1%} {c.median_ratio:>7.3f} {c.worst_ratio:>7.3f} "
                   f"{c.mean_transitions:>6.2f} {c.same_as_policy:>8.1%}")


def _chain(grasps: tuple[int, ...]) -> str:
    return "-".join(str(grasp_id(g)) for g in grasps)


def paper_ball_json(
    result: PaperBallResult, object_id: str, names: dict[int, str], random_seed: int
) -> dict[str, Any]:
    """The experiment's numbers with grasp numbers (1-33) instead of indices."""
    def sequence(plan: Any) -> dict[str, Any]:
        return {"grasps": [grasp_id(g) for g in plan.grasps],
                "names": [names[grasp_id(g)] for g in plan.grasps],
                "policy_probability": plan.policy_probability,
                "success_probability": plan.success_probability}

    return {
        "object": object_id,
        "prior_strength": result.prior_strength,
        "subjects": PAPER_SUBJECTS,
        "random_seed": random_seed,
        "population": {"concentration": PAPER_POPULATION.concentration,
                       "subject_concentration": PAPER_POPULATION.subject_concentration,
                       "novel_fraction": PAPER_POPULATION.novel_fraction,
                       "novel_mass": PAPER_POPULATION.novel_mass},
        "queried": [{"start": grasp_id(s), "goal": grasp_id(g)} for s, g in result.queried],
        "recordings": [{"subject": f"S{r.subject + 1}", "sequence": [grasp_id(g) for g in r.grasps]}
                       for r in result.recordings],
        "summary": {
            "modified": len(result.modified),
            "decreased": sum(c.delta > 0 for c in result.modified),
            "increased": len(result.gained),
            "increased_by_reason": result.gained_reasons(),
            "mean_delta_modified": float(np.mean([c.delta for c in result.modified])),
            "plans_changed": len(result.plan_changes),
        },
        "parent_sets": [
            {"start": grasp_id(c.state), "goal": grasp_id(c.goal), "queried": c.queried,
             "observations": c.observations, "normalized_before": c.normalized_before,
             "normalized_after": c.normalized_after, "delta": c.delta,
             "entropy_before": c.entropy_before, "entropy_after": c.entropy_after,
             "actions_before": c.actions_before, "actions_after": c.actions_after,
             "reason": c.reason or None}
            for c in result.changes
        ],
        "plan_changes": [{"start": grasp_id(c.start), "goal": grasp_id(c.goal),
                          "before": sequence(c.before), "after": sequence(c.after)}
                         for c in result.plan_changes],
    }


def draw_entropy_changes(result: PaperBallResult, object_id: str, path: Path) -> None:
    """Fig. 8: H' before (blue) and after (yellow) learning and the difference (red) for every
    modified parent set, plus the histogram of the differences."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    modified = sorted(result.modified, key=lambda c: (-c.normalized_before, c.state, c.goal))
    x = np.arange(len(modified))
    figure, (bars, histogram) = plt.subplots(
        2, 1, figsize=(max(10, len(modified) * 0.18), 8), gridspec_kw={"height_ratios": [2, 1]})
    bars.bar(x - 0.2, [c.normalized_before for c in modified], 0.4, color="tab:blue",
             label="before learning")
    bars.bar(x + 0.2, [c.normalized_after for c in modified], 0.4, color="gold",
             label="after learning")
    delta = np.array([c.delta for c in modified])
    twin = bars.twinx()
    twin.bar(x, delta, 0.25, color="tab:red", label="Delta = before - after")
    twin.axhline(0, color="tab:red", linewidth=0.5)
    twin.set_ylabel("Delta H'", color="tab:red")
    lowest = min(c.normalized_after for c in modified) if modified else 0.0
    bars.set_ylim(max(0.0, lowest - 0.05), 1.0)
    bars.set_ylabel("normalised entropy H' (eq. 19)")
    bars.set_xticks(x, [f"{grasp_id(c.state)}>{grasp_id(c.goal)}{'*' if c.queried else ''}"
                        for c in modified], rotation=90, fontsize=6)
    bars.set_xlabel("parent set start>goal (* queried)")
    handles = bars.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    bars.legend(handles=handles, loc="lower left", fontsize=8)
    bars.set_title(f"{object_id}: entropy of every modified parent set before and after "
                   f"{len(result.recordings)} recordings ({len(modified)} modified, "
                   f"{len(result.gained)} gained entropy)")
    histogram.hist(delta, bins=30, color="tab:red")
    histogram.axvline(0, color="black", linewidth=0.8)
    histogram.set_xlabel("Delta H' = before - after (< 0: entropy grew)")
    histogram.set_ylabel("parent sets")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def draw_plan_changes(
    result: PaperBallResult, object_id: str, names: dict[int, str], path: Path, limit: int = 8
) -> None:
    """Fig. 9: best sequences before and after learning, for the plans that changed."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    shown = sorted(result.plan_changes,
                   key=lambda c: -abs(c.after.policy_probability - c.before.policy_probability))
    shown = shown[:limit]
    rows = max(1, len(shown))
    longest = max((len(p.grasps) for c in shown for p in (c.before, c.after)), default=2)
    width = 2.1 + 1.8 * longest + 0.2
    figure, axis = plt.subplots(figsize=(width, 1.2 + 1.3 * rows))
    axis.set_axis_off()
    axis.set_xlim(0, width)
    axis.set_ylim(-1.3 * rows, 0.6)
    if not shown:
        axis.text(0.2, 0, "no best plan changed", fontsize=12)
    for row, change in enumerate(shown):
        top = -1.3 * row
        for offset, label, plan, colour in ((0.0, "before", change.before, "tab:blue"),
                                            (-0.55, "after", change.after, "goldenrod")):
            axis.text(0.0, top + offset, f"{label} (q={plan.policy_probability:.3f})",
                      fontsize=8, va="center")
            for position, grasp in enumerate(plan.grasps):
                number = grasp_id(grasp)
                axis.text(2.1 + position * 1.8, top + offset, f"{number} {names[number]}",
                          fontsize=7, va="center", ha="left",
                          bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": colour})
                if position:
                    axis.annotate("", xy=(2.1 + position * 1.8, top + offset),
                                  xytext=(2.1 + position * 1.8 - 0.45, top + offset),
                                  arrowprops={"arrowstyle": "->", "color": colour})
    axis.set_title(f"{object_id}: best sequences whose generation changed with learning "
                   f"({len(shown)} of {len(result.plan_changes)}, largest change first)")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def register(app: typer.Typer) -> None:
    """Add `simulate` and `experiment paper-ball` to the `inhand` command line."""
    app.command("simulate")(simulate)
    app.add_typer(experiment_app, name="experiment")
