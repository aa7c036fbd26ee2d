"""The learning-science experiments on the seed lab, with grasp ids: the active-learning loop
against simulated subjects (`model.simulation`) and the paper's ball experiment (IV,
`model.experiment`), each with the JSON document the CLI writes."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.model.experiment import PAPER_POPULATION, PAPER_SUBJECTS, PaperBallResult
from app.model.experiment import paper_ball_experiment as run_paper_ball
from app.model.lab import LabModel
from app.model.planning import PlannedSequence
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.model.simulation import LearningCurves, PopulationSettings, run_learning_loop
from app.model.strategies import PAPER_BATCH, STRATEGY_NAMES, strategy
from app.seed import SeedData, load_seed
from app.services.errors import InvalidInput
from app.services.model_inputs import seed_inputs

#: Strategies compared when none is named.
DEFAULT_STRATEGIES = ("entropy", "random", "expected-kl", "expected-kl-path", "batch-entropy")

#: The curves' scores and what each measures.
METRICS = {
    "kl": "mean KL(target || learned), nats",
    "plan_agreement": "best plan = target's (fraction)",
    "normalized_entropy": "mean normalised entropy H'",
    "best_gain": "expected gain of best next query, nats",
}


@dataclass(frozen=True, slots=True)
class SeedLab:
    """The seed data and its model with the paper's hyperparameters (D = 5, easy 0.8 / complex
    0.2 / impossible 0, h_i = 30)."""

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
    """One `inhand simulate` run: object, strategies, recordings, subjects and populations."""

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


def check_simulation(lab: SeedLab, settings: SimulationSettings) -> int:
    """The index of the settings' object, once its strategies are known ones (InvalidInput
    naming the first bad one)."""
    for name in settings.strategies:
        if name not in STRATEGY_NAMES:
            raise InvalidInput(f"unknown strategy {name!r}; allowed: "
                               f"{', '.join(STRATEGY_NAMES)}", ("strategy",))
    return lab.object_index(settings.object)


def simulate(
    lab: SeedLab, settings: SimulationSettings,
    progress: Callable[[int, int], None] | None = None,
) -> LearningCurves:
    """Run the learning loop of every strategy (`model.simulation.run_learning_loop`);
    `progress(done, total)` hears of each recording."""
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
