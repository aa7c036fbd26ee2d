"""The inference of success probabilities checked in simulation.

A hidden p_true, subjects who choose by q ~ Q*(p_true) with their habits, and how close the inferred
p comes (`inference`).

Hidden truth. Per object, p_true starts from the expert's P; a fraction `moved` of the possible
transitions between the object's grasps is moved off its class (easy to U(0.1, 0.5), complex to
U(0.5, 0.95)), and a fraction `opened` of the impossible ones between its grasps is possible
after all, U(0.1, 0.8). Subjects: the population of `simulation.human_population` around the
policy p_true gives (eqs. 13-16), each recording a query drawn uniformly from the (start, goal)
pairs both P and p_true can plan, subjects in turn (`simulation.demonstrate`).

Scores, over the transitions between the object's grasps: the mean absolute error of p against
p_true; the class accuracy (classes by p: impossible below 0.1, complex below 0.5, easy above,
the midpoints of 0, 0.2 and 0.8); and the success regret of the plans chosen with p, for every
pair the mean of 1 - p_true(chain) / V_true (the best chain by p within D, II-D, scored by its
success under p_true against the best there is).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from app.model.experiments.simulation import PopulationSettings, demonstrate, human_population
from app.model.inference import SuccessPrior, best_chains, infer_success
from app.model.lab import LabModel, build_lab_model
from app.model.learning import count_tensor, observations
from app.model.mdp import reach_values
from app.model.policy import ParentSetStatus

#: Class boundaries of p: the midpoints of impossible (0), complex (0.2) and easy (0.8).
CLASS_BOUNDS = (0.1, 0.5)


@dataclass(frozen=True, slots=True)
class HiddenSuccessSettings:
    """How far p_true lies from the expert's classes (module docstring)."""

    moved: float = 0.25
    opened: float = 0.25

    def __post_init__(self) -> None:
        if not (0.0 <= self.moved <= 1.0 and 0.0 <= self.opened <= 1.0):
            raise ValueError("moved and opened fractions must lie in [0, 1]")


def object_grasps(success: NDArray[np.floating]) -> NDArray[np.bool_]:
    """(N,) bool: the grasps an object's P (N, N) allows (some move into or out of them)."""
    off = np.array(success, dtype=np.float64)
    np.fill_diagonal(off, 0.0)
    return (off.sum(axis=0) + off.sum(axis=1)) > 0


def transitions_between(grasps: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N, N) bool: the moves i -> j, i != j, between the given grasps."""
    return grasps[:, None] & grasps[None, :] & ~np.eye(grasps.size, dtype=bool)


def hidden_success(
    expert: NDArray[np.floating], settings: HiddenSuccessSettings, rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Given one object's expert P (N, N), return a p_true (N, N) (module docstring)."""
    expert = np.asarray(expert, dtype=np.float64)
    cells = transitions_between(object_grasps(expert))
    truth = expert.copy()
    draw = rng.random(expert.shape)
    moved = cells & (expert > 0) & (draw < settings.moved)
    easy = expert >= CLASS_BOUNDS[1]
    truth[moved & easy] = rng.uniform(0.1, 0.5, expert.shape)[moved & easy]
    truth[moved & ~easy] = rng.uniform(0.5, 0.95, expert.shape)[moved & ~easy]
    opened = cells & (expert == 0) & (draw < settings.opened)
    truth[opened] = rng.uniform(0.1, 0.8, expert.shape)[opened]
    return truth


def success_classes(p: NDArray[np.floating]) -> NDArray[np.int8]:
    """The class of each p: 0 impossible, 1 complex, 2 easy (`CLASS_BOUNDS`)."""
    return np.searchsorted(np.asarray(CLASS_BOUNDS), p, side="right").astype(np.int8)


def plan_success(
    plan_p: NDArray[np.floating], true_p: NDArray[np.floating], horizon: int,
    starts: NDArray[np.integer], goals: NDArray[np.integer],
) -> NDArray[np.float64]:
    """The success under p_true (P,) of each pair's best chain by plan_p (N, N) within D.

    The chains are `inference.best_chains`; 0 where plan_p has no chain.
    """
    chains = best_chains(np.asarray(plan_p, dtype=np.float64)[None], horizon)
    here = np.asarray(starts, dtype=np.int64).copy()
    goals = np.asarray(goals, dtype=np.int64)
    success = np.ones(here.shape)
    for r in range(horizon, 0, -1):
        there = chains.moves[r - 1, 0, here, goals]
        success *= np.where(there != here, true_p[here, there], 1.0)
        here = there
    return np.where(here == goals, success, 0.0)


def success_regret(
    plan_p: NDArray[np.floating], true_p: NDArray[np.floating], horizon: int,
    starts: NDArray[np.integer], goals: NDArray[np.integer],
) -> float:
    """Mean over the pairs of 1 - p_true(chain by plan_p) / V_true(start, goal)."""
    best = reach_values(np.asarray(true_p, dtype=np.float64)[None], horizon)[0, starts, goals]
    return float(np.mean(1.0 - plan_success(plan_p, true_p, horizon, starts, goals) / best))


@dataclass(frozen=True, slots=True)
class InferenceScores:
    """One checkpoint's scores of the inferred and the expert's p against p_true."""

    inferred_error: float
    expert_error: float
    inferred_class_accuracy: float
    expert_class_accuracy: float
    inferred_success_regret: float
    expert_success_regret: float


def score_inference(
    inferred: NDArray[np.floating], expert: NDArray[np.floating], truth: NDArray[np.floating],
    horizon: int, starts: NDArray[np.integer], goals: NDArray[np.integer],
) -> InferenceScores:
    """The scores (module docstring) of one object's inferred and expert P (N, N)."""
    cells = transitions_between(object_grasps(expert) | object_grasps(truth))
    return InferenceScores(
        inferred_error=float(np.abs(inferred - truth)[cells].mean()),
        expert_error=float(np.abs(expert - truth)[cells].mean()),
        inferred_class_accuracy=float(np.mean(success_classes(inferred[cells])
                                              == success_classes(truth[cells]))),
        expert_class_accuracy=float(np.mean(success_classes(expert[cells])
                                            == success_classes(truth[cells]))),
        inferred_success_regret=success_regret(inferred, truth, horizon, starts, goals),
        expert_success_regret=success_regret(expert, truth, horizon, starts, goals),
    )


_POPULATION = PopulationSettings()
_PRIOR = SuccessPrior()


@dataclass(frozen=True, slots=True)
class InferenceCurves:
    """Scores (seeds, checkpoints) of each `InferenceScores` field after `recordings` recordings.

    `recordings` is (checkpoints,), of one object.
    """

    object_index: int
    recordings: NDArray[np.int64]
    scores: dict[str, NDArray[np.float64]]


def run_inference_validation(
    model: LabModel,
    *,
    object_index: int,
    recordings: Sequence[int],
    subjects: int,
    seeds: int,
    rng: np.random.Generator,
    population: PopulationSettings = _POPULATION,
    hidden: HiddenSuccessSettings = HiddenSuccessSettings(),
    prior: SuccessPrior = _PRIOR,
    progress: Callable[[int, int], None] | None = None,
) -> InferenceCurves:
    """Scores of inferring p from the first n recorded answers, for `seeds` hidden p_true.

    For each seed's p_true of one object, record up to max(recordings) answers and infer p from the
    first n of them for every n in `recordings`.
    """
    checkpoints = np.unique(np.asarray(recordings, dtype=np.int64))
    if checkpoints.size == 0 or checkpoints[0] < 0 or seeds < 1 or subjects < 1:
        raise ValueError("recordings must be >= 0, seeds and subjects >= 1")
    expert = model.success[object_index]
    names = [f.name for f in fields(InferenceScores)]
    scores = {name: np.zeros((seeds, checkpoints.size)) for name in names}
    done, total = 0, seeds * int(checkpoints[-1])
    for seed, seed_rng in enumerate(rng.spawn(seeds)):
        truth = hidden_success(expert, hidden, seed_rng)
        truth_model = build_lab_model(transition_p=truth[None],
                                      feasible=np.ones((1, model.n_grasps), dtype=bool),
                                      horizon=model.horizon, prior_strength=1.0)
        people = human_population(truth_model.prior, truth_model.success, subjects, seed_rng,
                                  population)
        plannable = ((truth_model.prior_status[0] == ParentSetStatus.DECIDED)
                     & (model.prior_status[object_index] == ParentSetStatus.DECIDED))
        starts, goals = np.nonzero(plannable)
        observed, made = [], 0
        for c, wanted in enumerate(checkpoints):
            while made < wanted:
                pair = int(seed_rng.integers(starts.size))
                answer = demonstrate(people.subjects[made % subjects], 0, int(starts[pair]),
                                     int(goals[pair]), model.horizon, seed_rng)
                observed.extend((0, o) for o in observations(answer, model.horizon))
                made += 1
                done += 1
                if progress is not None:
                    progress(done, total)
            counts = count_tensor(observed, 1, model.n_grasps)
            inferred = infer_success(expert[None], counts, model.horizon, prior).p[0]
            found = score_inference(inferred, expert, truth, model.horizon, starts, goals)
            for name in names:
                scores[name][seed, c] = getattr(found, name)
    return InferenceCurves(object_index=object_index, recordings=checkpoints, scores=scores)
