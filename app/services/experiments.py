"""The learning-science experiments on the seed lab, with grasp ids.

The active-learning loop against simulated subjects (`model.experiments.simulation`) and the paper's
ball experiment (IV, `model.experiments.paper`), each with the JSON document the CLI writes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.errors import InvalidInput
from app.model.active.stopping import DEFAULT_MOST_CHANGED, DEFAULT_STOP_WINDOW
from app.model.active.strategies import LOOKAHEAD_RECORDINGS, PAPER_BATCH, STRATEGY_NAMES, strategy
from app.model.experiments.inference_simulation import (
    HiddenSuccessSettings,
    InferenceCurves,
    run_inference_validation,
)
from app.model.experiments.paper import PAPER_POPULATION, PAPER_SUBJECTS, PaperBallResult
from app.model.experiments.paper import paper_ball_experiment as run_paper_ball
from app.model.experiments.simulation import (
    LearningCurves,
    PopulationSettings,
    first_crossing,
    run_learning_loop,
)
from app.model.inference import SuccessPrior
from app.model.lab import LabModel
from app.model.planning.table import PlannedSequence
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.seed import SeedData, load_seed
from app.services.lab.inputs import seed_inputs

#: Strategies compared when none is named.
DEFAULT_STRATEGIES = ("entropy", "random", "margin", "expected-kl", "expected-kl-path",
                      "expected-plan-change")

#: The curves' scores and what each measures.
METRICS = {
    "plan_regret": "plan regret (1 - mean score under the truth)",
    "plan_agreement": "plan agreement (fraction of plans scoring 1)",
    "kl": "mean KL(target || learned), nats",
    "normalized_entropy": "mean normalised entropy H'",
    "best_plan_change": "most expected plan changes of a next query",
    "best_plan_change_ahead": "the same per recording over the next "
                              f"{LOOKAHEAD_RECORDINGS} of each parent set",
    "expected_plan_agreement": "the posterior's expected plan agreement",
}

#: Recordings over which the windowed stopping rule needs the measure to stay below threshold.
STOP_WINDOW = 200

#: Object id of a whole-lab campaign (the strategy also picks the object).
CAMPAIGN = "all"

#: Recordings random may use to halve the initial plan regret: the budget the strategies are
#: measured against.
TARGET_BUDGET = 2000


@dataclass(frozen=True, slots=True)
class SeedLab:
    """The seed data and its model with the paper's hyperparameters.

    D = 5, easy 0.8 / complex 0.2 / impossible 0, h_i = 30.
    """

    seed: SeedData
    model: LabModel

    @classmethod
    def load(cls) -> SeedLab:
        """The seed lab of seed_data/."""
        seed = load_seed()
        return cls(seed, seed_inputs(seed).build())

    def object_index(self, object_id: str) -> int:
        """The index of an object (InvalidInput naming the allowed ids)."""
        ids = [o.id for o in self.seed.objects]
        if object_id not in ids:
            raise InvalidInput(f"unknown object {object_id!r}; allowed: {', '.join(ids)}",
                               ("object",))
        return ids.index(object_id)

    def grasp_ids(self, indices: Sequence[int]) -> list[int]:
        """Grasp ids of array indices."""
        return [self.seed.grasps[i].id for i in indices]


@dataclass(frozen=True, slots=True)
class SimulationSettings:
    """One `inhand experiment simulate` run: object, strategies, budget, subjects, populations."""

    object: str = "ball"
    strategies: tuple[str, ...] = DEFAULT_STRATEGIES
    budget: int = 200
    subjects: int = 5
    seeds: int = 10
    batch: int = PAPER_BATCH
    checkpoint_every: int = 10
    population: PopulationSettings = field(default_factory=PopulationSettings)
    random_seed: int = 0

    def document(self, lab: SeedLab) -> dict[str, Any]:
        """The settings as written in the JSON report."""
        return {"object": self.object, "budget": self.budget, "subjects": self.subjects,
                "seeds": self.seeds, "batch": self.batch, "random_seed": self.random_seed,
                "horizon": lab.model.horizon, "prior_strength": DEFAULT_PRIOR_STRENGTH,
                "concentration": self.population.concentration,
                "subject_concentration": self.population.subject_concentration,
                "novel_fraction": self.population.novel_fraction}


def check_simulation(lab: SeedLab, settings: SimulationSettings) -> int | None:
    """The index of the settings' object (None: the campaign, object "all"), strategies checked.

    InvalidInput names the first strategy that is not a known one.
    """
    for name in settings.strategies:
        if name not in STRATEGY_NAMES:
            raise InvalidInput(f"unknown strategy {name!r}; allowed: "
                               f"{', '.join(STRATEGY_NAMES)}", ("strategy",))
    if settings.object == CAMPAIGN:
        return None
    return lab.object_index(settings.object)


def simulate(
    lab: SeedLab, settings: SimulationSettings,
    progress: Callable[[int, int], None] | None = None,
) -> LearningCurves:
    """Run the learning loop of every strategy; `progress(done, total)` hears of each recording.

    The loop is `model.experiments.simulation.run_learning_loop`.
    """
    return run_learning_loop(
        lab.model, object_index=check_simulation(lab, settings),
        strategies=[strategy(name, settings.batch) for name in settings.strategies],
        budget=settings.budget, subjects=settings.subjects, seeds=settings.seeds,
        rng=np.random.default_rng(settings.random_seed), population=settings.population,
        checkpoint_every=settings.checkpoint_every, progress=progress)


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
            for metric in METRICS
        }
        # Per seed, what the stopping rules read (NaN, no window yet: None).
        table[name]["by_seed"] = {
            "plan_agreement": curves.plan_agreement[s].tolist(),
            "plan_regret": curves.plan_regret[s].tolist(),
            **{f"changed_plans_{window}": np.where(np.isnan(values[s]), None, values[s]).tolist()
               for window, values in curves.changed_plans.items()},
        }
    return table


def _paired(values: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of per-seed differences.

    The same populations face every strategy.
    """
    difference = values - reference
    se = float(difference.std(ddof=1) / np.sqrt(len(difference))) if len(difference) > 1 else 0.0
    return float(difference.mean()), se


def stopping_rule(
    curves: LearningCurves, strategy_index: int, threshold: float,
    measure: str = "best_plan_change", window: int = 0,
) -> dict[str, float | None]:
    """Where a stopping rule first fires, per seed, and what stopping there costs.

    Mean recordings at the stop, recordings saved against the budget, and plan agreement /
    regret at the stop minus at the budget. The rule: the measure (a curve of `curves`) is below
    the threshold at every checkpoint of the last `window` recordings (0: at this one).
    """
    budget = int(curves.demonstrations[-1])
    x = curves.demonstrations
    stops, agreement, regret = [], [], []
    for seed in range(curves.kl.shape[1]):
        above = getattr(curves, measure)[strategy_index, seed] >= threshold
        # The last checkpoint at or above the threshold up to each one (-1: none yet).
        last_above = np.maximum.accumulate(np.where(above, np.arange(len(x)), -1))
        since = np.where(last_above >= 0, x - x[np.maximum(last_above, 0)], x + 1)
        fires = np.flatnonzero(~above & (x >= window) & (since > window))
        c = int(fires[0]) if fires.size else len(x) - 1
        stops.append(int(curves.demonstrations[c]))
        agreement.append(curves.plan_agreement[strategy_index, seed, c]
                         - curves.plan_agreement[strategy_index, seed, -1])
        regret.append(curves.plan_regret[strategy_index, seed, c]
                      - curves.plan_regret[strategy_index, seed, -1])
    return {"threshold": threshold, "recordings_at_stop": float(np.mean(stops)),
            "recordings_saved": float(budget - np.mean(stops)),
            "plan_agreement_cost": float(-np.mean(agreement)),
            "plan_regret_cost": float(np.mean(regret))}


def settled_rule(
    curves: LearningCurves, strategy_index: int, window: int = DEFAULT_STOP_WINDOW,
    most_changed: float = DEFAULT_MOST_CHANGED,
) -> dict[str, float | None]:
    """Where the stopping rule first fires, per seed, and what stopping there costs.

    The rule (`stopping`): fewer than a fraction `most_changed` of the plans changed over the last
    `window` recordings; the costs as `stopping_rule`. Also what stopping after 70 % of the budget
    would cost whatever the rule (`fixed_70_agreement_cost`): what any rule saving 30 % there costs.
    """
    x = curves.demonstrations
    budget = int(x[-1])
    changed = curves.changed_plans[window][strategy_index]
    stops, agreement, regret, fixed = [], [], [], []
    at_70 = int(np.flatnonzero(x <= 0.7 * budget)[-1])
    for seed in range(curves.kl.shape[1]):
        fires = np.flatnonzero(changed[seed] < most_changed)  # NaN (too early) never fires
        c = int(fires[0]) if fires.size else len(x) - 1
        stops.append(int(x[c]))
        agreement.append(curves.plan_agreement[strategy_index, seed, c]
                         - curves.plan_agreement[strategy_index, seed, -1])
        regret.append(curves.plan_regret[strategy_index, seed, c]
                      - curves.plan_regret[strategy_index, seed, -1])
        fixed.append(curves.plan_agreement[strategy_index, seed, at_70]
                     - curves.plan_agreement[strategy_index, seed, -1])
    return {"window": window, "most_changed": most_changed,
            "recordings_at_stop": float(np.mean(stops)),
            "recordings_saved": float(budget - np.mean(stops)),
            "plan_agreement_cost": float(-np.mean(agreement)),
            "plan_regret_cost": float(np.mean(regret)),
            "fixed_70_recordings": int(x[at_70]),
            "fixed_70_agreement_cost": float(-np.mean(fixed))}


def curve_summary(curves: LearningCurves, stop_threshold: float) -> dict[str, Any]:
    """Final scores per strategy against random, the recordings each needs, and the stopping's cost.

    Paired differences against random (or the first strategy), the recordings each needs to halve
    the initial plan regret and to reach the KL random reaches with the whole budget, and what the
    stopping advice saves and costs.
    """
    reference = "random" if "random" in curves.strategies else curves.strategies[0]
    r = curves.strategies.index(reference)
    target_kl = float(curves.kl[r].mean(axis=0)[-1])
    initial_regret = float(curves.plan_regret[:, :, 0].mean())
    to_kl = curves.demonstrations_to_reach(target_kl)
    to_half = curves.demonstrations_to_reach(initial_regret / 2, "plan_regret")
    budget = int(curves.demonstrations[-1])
    rows = {}
    for s, name in enumerate(curves.strategies):
        regret, agreement, kl = (curves.plan_regret[s, :, -1], curves.plan_agreement[s, :, -1],
                                 curves.kl[s, :, -1])
        regret_diff, regret_se = _paired(regret, curves.plan_regret[r, :, -1])
        agreement_diff, agreement_se = _paired(agreement, curves.plan_agreement[r, :, -1])
        kl_diff, kl_se = _paired(kl, curves.kl[r, :, -1])
        rows[name] = {
            "plan_regret": float(regret.mean()), "plan_regret_std": float(regret.std()),
            "plan_regret_minus_reference": regret_diff, "plan_regret_minus_reference_se": regret_se,
            "plan_agreement": float(agreement.mean()),
            "plan_agreement_std": float(agreement.std()),
            "plan_agreement_minus_reference": agreement_diff,
            "plan_agreement_minus_reference_se": agreement_se,
            "kl": float(kl.mean()), "kl_std": float(kl.std()),
            "kl_minus_reference": kl_diff, "kl_minus_reference_se": kl_se,
            "normalized_entropy": float(curves.normalized_entropy[s, :, -1].mean()),
            "best_plan_change": float(curves.best_plan_change[s, :, -1].mean()),
            "recordings_to_half_regret": to_half[name],
            "recordings_to_half_regret_by_seed": [
                first_crossing(curves.demonstrations, curve, initial_regret / 2)
                for curve in curves.plan_regret[s]],
            "recordings_to_reference_kl": to_kl[name],
            "recordings_saved": None if to_kl[name] is None else budget - to_kl[name],
            "stopping": stopping_rule(curves, s, stop_threshold),
            "stopping_window": stopping_rule(curves, s, stop_threshold, window=STOP_WINDOW),
            "stopping_ahead": stopping_rule(curves, s, stop_threshold,
                                            measure="best_plan_change_ahead"),
            "stopping_settled": settled_rule(curves, s),
            "expected_plan_agreement": float(curves.expected_plan_agreement[s, :, -1].mean()),
        }
    return {"reference": reference, "reference_kl": target_kl, "budget": budget,
            "initial_kl": float(curves.kl[:, :, 0].mean()), "initial_plan_regret": initial_regret,
            "initial_plan_agreement": float(curves.plan_agreement[:, :, 0].mean()),
            "strategies": rows}


@dataclass(frozen=True, slots=True)
class InferenceSettings:
    """One `inhand experiment inference` run.

    Object, checkpoints, subjects, populations, the hidden p_true's distance from the expert and
    the inference's prior.
    """

    object: str = "ball"
    recordings: tuple[int, ...] = (0, 100, 300, 1000)
    subjects: int = 5
    seeds: int = 5
    population: PopulationSettings = field(default_factory=PopulationSettings)
    hidden: HiddenSuccessSettings = field(default_factory=HiddenSuccessSettings)
    prior: SuccessPrior = field(default_factory=SuccessPrior)
    random_seed: int = 0

    def document(self, lab: SeedLab) -> dict[str, Any]:
        """The settings as written in the JSON report."""
        return {"object": self.object, "recordings": list(self.recordings),
                "subjects": self.subjects, "seeds": self.seeds, "random_seed": self.random_seed,
                "horizon": lab.model.horizon,
                "concentration": self.population.concentration,
                "subject_concentration": self.population.subject_concentration,
                "moved": self.hidden.moved, "opened": self.hidden.opened,
                "prior_strength": self.prior.strength, "expert_doubt": self.prior.doubt}


def infer_in_simulation(
    lab: SeedLab, settings: InferenceSettings,
    progress: Callable[[int, int], None] | None = None,
) -> InferenceCurves:
    """The inference checked against hidden p_true (`model.experiments.inference_simulation`)."""
    return run_inference_validation(
        lab.model, object_index=lab.object_index(settings.object),
        recordings=settings.recordings, subjects=settings.subjects, seeds=settings.seeds,
        rng=np.random.default_rng(settings.random_seed), population=settings.population,
        hidden=settings.hidden, prior=settings.prior, progress=progress)


def inference_table(curves: InferenceCurves) -> list[dict[str, Any]]:
    """Per checkpoint: the recordings and each score's mean and standard deviation over seeds.

    With the ratios of the inferred p's error and success regret to the expert's.
    """
    rows = []
    for c, recordings in enumerate(curves.recordings.tolist()):
        row: dict[str, Any] = {"recordings": recordings}
        for name, values in curves.scores.items():
            row[name] = float(values[:, c].mean())
            row[f"{name}_std"] = float(values[:, c].std())
        for measure in ("error", "success_regret"):
            expert = row[f"expert_{measure}"]
            row[f"{measure}_ratio"] = row[f"inferred_{measure}"] / expert if expert else None
        rows.append(row)
    return rows


def paper_ball(lab: SeedLab, object_id: str, random_seed: int) -> PaperBallResult:
    """The paper's experiment (IV) on one object of the seed lab."""
    return run_paper_ball(lab.model, lab.object_index(object_id),
                          np.random.default_rng(random_seed))


def paper_ball_document(
    lab: SeedLab, result: PaperBallResult, object_id: str, random_seed: int
) -> dict[str, Any]:
    """The experiment's numbers with grasp ids instead of indices."""
    names = {g.id: g.name for g in lab.seed.grasps}

    def sequence(plan: PlannedSequence) -> dict[str, Any]:
        grasps = lab.grasp_ids(plan.grasps)
        return {"grasps": grasps, "names": [names[g] for g in grasps],
                "policy_probability": plan.policy_probability,
                "success_probability": plan.success_probability}

    def ids(state: int, goal: int) -> dict[str, int]:
        start_id, goal_id = lab.grasp_ids([state, goal])
        return {"start": start_id, "goal": goal_id}

    return {
        "object": object_id,
        "prior_strength": result.prior_strength,
        "subjects": PAPER_SUBJECTS,
        "random_seed": random_seed,
        "population": {"concentration": PAPER_POPULATION.concentration,
                       "subject_concentration": PAPER_POPULATION.subject_concentration,
                       "novel_fraction": PAPER_POPULATION.novel_fraction,
                       "novel_mass": PAPER_POPULATION.novel_mass},
        "queried": [ids(s, g) for s, g in result.queried],
        "recordings": [{"subject": f"S{r.subject + 1}", "sequence": lab.grasp_ids(r.grasps)}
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
            {**ids(c.state, c.goal), "queried": c.queried,
             "observations": c.observations, "normalized_before": c.normalized_before,
             "normalized_after": c.normalized_after, "delta": c.delta,
             "entropy_before": c.entropy_before, "entropy_after": c.entropy_after,
             "actions_before": c.actions_before, "actions_after": c.actions_after,
             "reason": c.reason or None}
            for c in result.changes
        ],
        "plan_changes": [{**ids(c.start, c.goal), "before": sequence(c.before),
                          "after": sequence(c.after)}
                         for c in result.plan_changes],
    }
