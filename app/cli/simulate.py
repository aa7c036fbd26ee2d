"""`inhand experiment simulate|paper-ball|inference|plan-orders`: measuring the method.

The active-learning loop measured against simulated subjects, the paper's ball experiment (IV)
and the inference of success probabilities from demonstrations (V) on the seed model, and how
the plan orders compare on a lab (II-D)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    command_group,
    print_json,
    print_table,
    progress_bar,
    read_lab,
    right,
    user_errors,
)
from app.cli.model_commands import PolicyOption
from app.figures.experiments import draw_entropy_changes, draw_learning_curves, draw_plan_changes
from app.model.active.stopping import DEFAULT_STOP_THRESHOLD
from app.model.active.strategies import PAPER_BATCH, STRATEGY_NAMES
from app.model.experiments.inference_simulation import HiddenSuccessSettings
from app.model.experiments.paper import PAPER_SUBJECTS
from app.model.experiments.simulation import PopulationSettings
from app.model.inference import SuccessPrior
from app.services import experiments, planning
from app.services.experiments import (
    CAMPAIGN,
    DEFAULT_STRATEGIES,
    InferenceSettings,
    SeedLab,
    SimulationSettings,
)

_DEFAULT_POPULATION = PopulationSettings()
SubjectConcentrationOption = Annotated[float, typer.Option(
    metavar="C", help="Dirichlet concentration of each subject around the shared habits.",
    min=1e-6)]
RandomSeedOption = Annotated[int, typer.Option("--random-seed", metavar="SEED",
                                               help="Seed of everything.")]
ObjectOrCampaignOption = Annotated[str, typer.Option(
    "--object", metavar="OBJECT", help=f"Object id, or {CAMPAIGN!r}: a whole-lab campaign where "
    "the strategy also picks the object.")]
JsonFileOption = Annotated[Path | None, typer.Option(
    "-o", "--output", metavar="FILE", help="Also write the results as JSON to FILE.",
    dir_okay=False)]
_DEFAULT_HIDDEN = HiddenSuccessSettings()
_DEFAULT_PRIOR = SuccessPrior()


def simulate(
    object_id: ObjectOrCampaignOption = "ball",
    strategies: Annotated[list[str] | None, typer.Option(
        "--strategy", metavar="STRATEGY",
        help=f"Query strategy, repeatable: {', '.join(STRATEGY_NAMES)} "
        f"[default: {', '.join(DEFAULT_STRATEGIES)}]", show_default=False)] = None,
    budget: Annotated[int, typer.Option(metavar="N", help="Recordings per run.", min=1)] = 200,
    subjects: Annotated[int, typer.Option(metavar="N", help="Simulated subjects.", min=1)] = 5,
    seeds: Annotated[int, typer.Option(metavar="N", help="Simulated populations (spread).",
                                       min=1)] = 10,
    batch: Annotated[int, typer.Option(metavar="N", help="Queries per batch of batch-* "
                                       "strategies.", min=1)] = PAPER_BATCH,
    checkpoint_every: Annotated[int, typer.Option(metavar="N", help="Recordings between scores.",
                                                  min=1)] = 10,
    concentration: Annotated[float, typer.Option(
        metavar="C", help="Dirichlet concentration of the shared habits around q0 (lower: "
        "further).",
        min=1e-6)] = _DEFAULT_POPULATION.concentration,
    subject_concentration: SubjectConcentrationOption = _DEFAULT_POPULATION.subject_concentration,
    novel_fraction: Annotated[float, typer.Option(
        metavar="FRACTION",
        help="Fraction of parent sets where humans use a move the expert called impossible.",
        min=0.0, max=1.0)] = _DEFAULT_POPULATION.novel_fraction,
    stop_threshold: Annotated[float, typer.Option(
        metavar="PLANS",
        help="Stopping advice: stop when the best next query is expected to change fewer plans.",
        min=0.0)] = DEFAULT_STOP_THRESHOLD,
    random_seed: RandomSeedOption = 0,
    json_file: JsonFileOption = None,
    png_file: Annotated[Path | None, typer.Option("--png", metavar="FILE",
                                                  help="Also draw the curves to this PNG.",
                                                  dir_okay=False)] = None,
) -> None:
    """Compare query strategies on simulated subjects.

    Runs the active-learning loop against simulated subjects and scores each strategy by plan
    regret, plan agreement and KL, paired against random."""
    settings = SimulationSettings(
        object=object_id, strategies=tuple(strategies or DEFAULT_STRATEGIES), budget=budget,
        subjects=subjects, seeds=seeds, batch=batch, checkpoint_every=checkpoint_every,
        population=PopulationSettings(concentration=concentration,
                                      subject_concentration=subject_concentration,
                                      novel_fraction=novel_fraction),
        random_seed=random_seed)
    lab = SeedLab.load()
    with user_errors():
        experiments.check_simulation(lab, settings)
    with progress_bar() as progress:
        task = progress.add_task("recordings", total=len(settings.strategies) * seeds * budget)
        curves = experiments.simulate(
            lab, settings, progress=lambda done, _total: progress.update(task, completed=done))
    summary = experiments.curve_summary(curves, stop_threshold)
    _print_summary(object_id, summary)
    if json_file is not None:
        json_file.write_text(json.dumps({"settings": settings.document(lab), "summary": summary,
                                         "curves": experiments.curve_table(curves)}, indent=2))
        typer.echo(f"wrote {json_file}")
    if png_file is not None:
        draw_learning_curves(curves, f"{object_id}: {subjects} subjects, {seeds} seeds", png_file)
        typer.echo(f"wrote {png_file}")


def _print_summary(object_id: str, summary: dict[str, Any]) -> None:
    """Print one line per strategy."""
    typer.echo(f"{object_id}: plan regret {summary['initial_plan_regret']:.4f} and agreement "
               f"{summary['initial_plan_agreement']:.3f} before learning, "
               f"KL(target || prior) = {summary['initial_kl']:.4f}; after {summary['budget']} "
               f"recordings, paired against {summary['reference']} (+- s.e.):")
    print_table(["strategy", right("regret"), right("+-sd"), right("vs ref"), right("+-se"),
                 right("agree"), right("vs ref"), right("KL"), right("vs ref"),
                 right("half regret"), right("stop at"), right("agree cost")],
                ([name, f"{row['plan_regret']:.4f}", f"{row['plan_regret_std']:.4f}",
                  f"{row['plan_regret_minus_reference']:+.4f}",
                  f"{row['plan_regret_minus_reference_se']:.4f}",
                  f"{row['plan_agreement']:.3f}",
                  f"{row['plan_agreement_minus_reference']:+.3f}",
                  f"{row['kl']:.4f}", f"{row['kl_minus_reference']:+.4f}",
                  _count(row["recordings_to_half_regret"], "{:.0f}"),
                  f"{row['stopping']['recordings_at_stop']:.0f}",
                  f"{row['stopping']['plan_agreement_cost']:+.3f}"]
                 for name, row in summary["strategies"].items()))


def _count(value: float | None, style: str) -> str:
    """A number of recordings, or '-' where the level is never reached."""
    return "-" if value is None else style.format(value)


experiment_app = command_group("Simulate active learning, reproduce the paper's experiments.")


@experiment_app.command("paper-ball")
def paper_ball(
    output: Annotated[Path, typer.Option("-o", "--output", metavar="DIR",
                                         help="Directory for PNG and JSON.",
                                         file_okay=False)] = Path("paper-ball"),
    object_id: ObjectOrCampaignOption = "ball",
    random_seed: Annotated[int, typer.Option("--random-seed", metavar="SEED",
                                             help="Seed of the subjects.")] = 0,
) -> None:
    """The paper's ball experiment (IV) and its figures 8 and 9.

    Figure 8: entropy before and after; figure 9: the plans that changed.

    h_i = 30, the 20 highest-entropy parent sets, 5 simulated subjects."""
    lab = SeedLab.load()
    with user_errors():
        result = experiments.paper_ball(lab, object_id, random_seed)
    document = experiments.paper_ball_document(lab, result, object_id, random_seed)
    output.mkdir(parents=True, exist_ok=True)
    (output / "paper_ball.json").write_text(json.dumps(document, indent=2))
    draw_entropy_changes(document, output / "fig8_entropy.png")
    draw_plan_changes(document, output / "fig9_plans.png")
    summary = document["summary"]
    typer.echo(f"{object_id}: {len(result.queried)} parent sets x {PAPER_SUBJECTS} subjects = "
               f"{len(result.recordings)} recordings; {summary['modified']} parent sets modified")
    typer.echo(f"entropy decreased for {summary['decreased']}, increased for "
               f"{summary['increased']} {summary['increased_by_reason'] or ''}; mean Delta H' = "
               f"{summary['mean_delta_modified']:+.4f}")
    typer.echo(f"{summary['plans_changed']} best plans changed")
    for change in document["plan_changes"][:5]:
        typer.echo(f"  {_chain(change['before']['grasps'])}  ->  "
                   f"{_chain(change['after']['grasps'])}")
    typer.echo(f"wrote {output / 'paper_ball.json'}, {output / 'fig8_entropy.png'}, "
               f"{output / 'fig9_plans.png'}")


@experiment_app.command("inference")
def inference(
    object_id: Annotated[str, typer.Option("--object", metavar="OBJECT",
                                           help="Object id.")] = "ball",
    recordings: Annotated[list[int] | None, typer.Option(
        "--recordings", metavar="N", help="Recordings after which p is inferred, repeatable "
        "[default: 0, 100, 300, 1000].", show_default=False, min=0)] = None,
    subjects: Annotated[int, typer.Option(metavar="N", help="Simulated subjects.", min=1)] = 5,
    seeds: Annotated[int, typer.Option(metavar="N", help="Hidden p_true and populations.",
                                       min=1)] = 5,
    moved: Annotated[float, typer.Option(
        metavar="FRACTION", help="Fraction of possible transitions p_true moves off their class.",
        min=0.0, max=1.0)] = _DEFAULT_HIDDEN.moved,
    opened: Annotated[float, typer.Option(
        metavar="FRACTION",
        help="Fraction of impossible transitions between the object's grasps p_true makes "
        "possible.", min=0.0, max=1.0)] = _DEFAULT_HIDDEN.opened,
    prior_strength: Annotated[float, typer.Option(
        metavar="H", help="Imaginary trials behind the expert's class of each p.",
        min=1e-6)] = _DEFAULT_PRIOR.strength,
    expert_doubt: Annotated[float, typer.Option(
        metavar="P", help="Prior chance that the expert's class of a transition is wrong.",
        min=0.0, max=0.99)] = _DEFAULT_PRIOR.doubt,
    concentration: Annotated[float, typer.Option(
        metavar="C", help="Dirichlet concentration of the shared habits around Q*(p_true).",
        min=1e-6)] = _DEFAULT_POPULATION.concentration,
    subject_concentration: SubjectConcentrationOption = _DEFAULT_POPULATION.subject_concentration,
    random_seed: RandomSeedOption = 0,
    json_file: JsonFileOption = None,
) -> None:
    """Infer success probabilities from simulated demonstrations.

    Simulated humans choose by q ~ Q*(p_true) (paper V); the inferred p and the expert's are
    both scored against the hidden p_true."""
    settings = InferenceSettings(
        object=object_id, recordings=tuple(recordings or (0, 100, 300, 1000)),
        subjects=subjects, seeds=seeds,
        population=PopulationSettings(concentration=concentration,
                                      subject_concentration=subject_concentration),
        hidden=HiddenSuccessSettings(moved=moved, opened=opened),
        prior=SuccessPrior(strength=prior_strength, doubt=expert_doubt),
        random_seed=random_seed)
    lab = SeedLab.load()
    with user_errors():
        lab.object_index(object_id)
    with progress_bar() as progress:
        task = progress.add_task("recordings", total=seeds * max(settings.recordings))
        curves = experiments.infer_in_simulation(
            lab, settings, progress=lambda done, _total: progress.update(task, completed=done))
    rows = experiments.inference_table(curves)
    typer.echo(f"{object_id}: {seeds} hidden p_true ({moved:.0%} of possible transitions off "
               f"their class, {opened:.0%} of impossible ones possible), {subjects} subjects; "
               f"prior strength {prior_strength:g}, expert doubt {expert_doubt:g}; mean over "
               "seeds, inferred against expert:")
    print_table(["recordings", right("p error"), right("expert"), right("ratio"),
                 right("class acc."), right("expert"), right("success regret"), right("expert"),
                 right("ratio")],
                ([row["recordings"], f"{row['inferred_error']:.4f}",
                  f"{row['expert_error']:.4f}", _ratio(row["error_ratio"]),
                  f"{row['inferred_class_accuracy']:.3f}",
                  f"{row['expert_class_accuracy']:.3f}",
                  f"{row['inferred_success_regret']:.4f}",
                  f"{row['expert_success_regret']:.4f}", _ratio(row["success_regret_ratio"])]
                 for row in rows))
    if json_file is not None:
        json_file.write_text(json.dumps({"settings": settings.document(lab), "table": rows},
                                        indent=2))
        typer.echo(f"wrote {json_file}")


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


@experiment_app.command("plan-orders")
def plan_orders(
    policy: PolicyOption = "initial",
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """How often each plan order's first sequence is the surest.

    The plan orders of II-D, over every (object, start, goal) with a plan in the lab."""
    comparisons = read_lab(database_url, lambda lab: planning.compare_orders(lab, policy=policy))
    if as_json:
        print_json(comparisons)
        return
    typer.echo(f"{comparisons[0].triples} (object, start, goal) with a plan, {policy} "
               "policy; first sequence vs the surest within the horizon:")
    print_table(["order", right("surest"), right("median"), right("worst"), right("moves"),
                 right("= policy")],
                ([c.order, f"{c.surest:.1%}", f"{c.median_ratio:.3f}", f"{c.worst_ratio:.3f}",
                  f"{c.mean_transitions:.2f}", f"{c.same_as_policy:.1%}"] for c in comparisons))


def _chain(grasps: list[int]) -> str:
    return "-".join(str(grasp) for grasp in grasps)

