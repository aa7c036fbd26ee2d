"""Simulated demonstrators and the active-learning loop run against them (III-B, IV).

Ground truth. The humans' shared habits are the initial policy q0 (eqs. 15-16) perturbed per
parent set by Dirichlet noise on its support, q* ~ Dir(c q0); optionally a fraction of parent
sets also puts some mass on a move the expert called impossible (p_ijm = 0) from which the goal
stays reachable. Each subject varies around the shared habits, q_s ~ Dir(c_s q*).

Answers. Asked a query (start, goal, object), a subject walks its own policy from start and the
operator keeps the walk only if it reaches the goal within the horizon D (a demonstration must,
`learning.observations`). A kept answer therefore moves first to j with probability
q_s(j | i, f) R_{D-1}(j, f) / R_D(i, f), R_r the probability of reaching f within r moves
(`answer_policy`); the learning target is the mean of these over subjects, since every
subject is asked equally often.

The loop. A strategy picks a batch of distinct queries of one object (or, in a whole-lab
campaign, of any object), subjects answer them in turn, eq. 17 absorbs every transition of every
answer; after each checkpoint the learned policy is scored against the target: mean
KL(target || learned) over parent sets, plan regret and plan agreement of the generated plans of
every decided (start, goal) pair (`plan_measures`), mean normalised entropy (eq. 19), and the
expected plan changes of the best next query (the stopping advice's measure).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from app.model.active.entropy import entropies
from app.model.active.scores import object_counts, object_plans
from app.model.active.stopping import changed_plans, object_plan_agreement
from app.model.active.strategies import (
    Strategy,
    object_belief,
    plan_change_ahead_values,
    plan_change_values,
)
from app.model.lab import LabModel, build_lab_model
from app.model.learning import observations
from app.model.planning.measures import PlanMeasures, plan_scores, truth_ratios
from app.model.planning.sampling import sample_sequences
from app.model.policy import ParentSetStatus, Policy, normalize_rows

#: Mixing weight of the base policy in a Dirichlet draw: gamma variates of tiny shape underflow
#: to 0, which would cut moves (and so answers) the base allows.
_SUPPORT_FLOOR = 1e-9

#: A subject who reaches the goal less often than this per walk is treated as unable to answer.
_MIN_ACCEPTANCE = 1e-6

#: Walks drawn at once while waiting for one that reaches the goal.
_MAX_WALKS = 100_000

#: Windows (recordings) over which runs count the plans that changed (the stopping rule's).
CHANGE_WINDOWS = (100, 200, 300)

#: Where the learned q is 0 but the target's is not, KL is infinite; count it as this q instead
#: (`missing_mass` reports how much target mass is concerned).
KL_FLOOR = 1e-6


class UnanswerableQuery(ValueError):
    """The subject's policy (practically) never reaches the goal from the start within D."""


@dataclass(frozen=True, slots=True)
class PopulationSettings:
    """How the simulated humans differ from the expert prior and from one another."""

    concentration: float = 20.0
    subject_concentration: float = 50.0
    novel_fraction: float = 0.0
    novel_mass: float = 0.2


@dataclass(frozen=True, slots=True)
class HumanPopulation:
    """The shared habits q* and each subject's policy, all (M, N, N, N) like the prior."""

    shared: Policy
    subjects: tuple[Policy, ...]


def perturb_policy(base: Policy, concentration: float, rng: np.random.Generator) -> Policy:
    """A policy drawn per decided parent set from Dir(concentration * base.q), on its support."""
    if concentration <= 0:
        raise ValueError("concentration must be > 0")
    shape = np.where(base.q > 0, concentration * base.q, 1.0)
    draws = np.where(base.q > 0, rng.gamma(shape), 0.0)
    totals = draws.sum(axis=-1, keepdims=True)
    noisy = np.divide(draws, totals, out=np.zeros_like(draws), where=totals > 0)
    mixed = (1.0 - _SUPPORT_FLOOR) * noisy + _SUPPORT_FLOOR * base.q
    return normalize_rows(mixed, base.status == ParentSetStatus.TERMINAL)


def add_novel_transitions(
    policy: Policy,
    success: NDArray[np.floating],
    fraction: float,
    mass: float,
    rng: np.random.Generator,
) -> Policy:
    """The policy with a `fraction` of decided parent sets moving `mass` to one impossible move.

    Each such parent set (i, f, m) moves `mass` of its probability to one move i -> j the expert
    called impossible (success[m, i, j] == 0) after which the policy can go on (j == f or (j, f, m)
    decided).
    """
    if not 0.0 <= fraction <= 1.0 or not 0.0 <= mass < 1.0:
        raise ValueError("novel fraction must lie in [0, 1] and novel mass in [0, 1)")
    n_grasps = policy.q.shape[-1]
    continues = policy.decided | np.eye(n_grasps, dtype=bool)  # (M, j, f)
    # candidate[m, i, f, j]: expert-impossible move i -> j, j != i, and (j, f) can go on.
    candidate = (success == 0)[:, :, None, :] & np.swapaxes(continues, 1, 2)[:, None, :, :]
    candidate &= ~np.eye(n_grasps, dtype=bool)[None, :, None, :]
    candidate &= policy.decided[..., None]
    chosen = candidate.any(axis=-1) & (rng.random(policy.status.shape) < fraction)
    keys = np.where(candidate, rng.random(candidate.shape), -1.0)
    novel = np.zeros_like(policy.q)
    np.put_along_axis(novel, keys.argmax(axis=-1)[..., None], 1.0, axis=-1)
    q = np.where(chosen[..., None], (1.0 - mass) * policy.q + mass * novel, policy.q)
    return Policy(q=q, status=policy.status.copy())


def human_population(
    prior: Policy,
    success: NDArray[np.floating],
    subjects: int,
    rng: np.random.Generator,
    settings: PopulationSettings = PopulationSettings(),
) -> HumanPopulation:
    """Given q0 and P (M, N, N), draw the shared habits and `subjects` individual policies."""
    if subjects < 1:
        raise ValueError("subjects must be >= 1")
    shared = perturb_policy(prior, settings.concentration, rng)
    if settings.novel_fraction > 0:
        shared = add_novel_transitions(
            shared, success, settings.novel_fraction, settings.novel_mass, rng
        )
    individual = tuple(
        perturb_policy(shared, settings.subject_concentration, rng) for _ in range(subjects)
    )
    return HumanPopulation(shared=shared, subjects=individual)


def reach_probability(q: NDArray[np.floating], moves: int) -> NDArray[np.float64]:
    """Return R (..., N, N), axes [object,] state, goal.

    The probability that a walk of q (..., N, N, N) from the state reaches the goal within
    `moves` moves (1 at the goal).
    """
    q = np.asarray(q, dtype=np.float64)
    at_goal = np.broadcast_to(np.eye(q.shape[-1]), q.shape[:-1])
    reach = at_goal.copy()
    for _ in range(moves):
        # q is 0 on terminal rows, so the goal stays at 1.
        reach = at_goal + np.einsum("...ifj,...jf->...if", q, reach)
    return reach


def answer_policy(policy: Policy, horizon: int) -> Policy:
    """The law of a recorded answer's first move: q(j | i, f) R_{D-1}(j, f) / R_D(i, f).

    The policy is walked from i and kept only when it reaches f within D moves.
    """
    onward = reach_probability(policy.q, horizon - 1)
    weights = policy.q * np.swapaxes(onward, -1, -2)[..., None, :, :]
    return normalize_rows(weights, policy.status == ParentSetStatus.TERMINAL)


def demonstrate(
    policy: Policy,
    object_index: int,
    start: int,
    goal: int,
    horizon: int,
    rng: np.random.Generator,
) -> tuple[int, ...]:
    """Return a subject's recorded answer to (start, goal, object).

    A walk of its policy that reaches the goal within the horizon (walks are drawn with
    `planning.sample_sequences` until one does). Raises UnanswerableQuery when that practically
    never happens.
    """
    weights = policy.q[object_index, :, goal, :]
    reach = np.eye(weights.shape[0])[goal]
    for _ in range(horizon):
        reach = np.eye(weights.shape[0])[goal] + weights @ reach
    acceptance = float(reach[start])
    if start == goal or acceptance < _MIN_ACCEPTANCE:
        raise UnanswerableQuery(
            f"subject reaches goal {goal} from {start} within {horizon} moves with probability "
            f"{acceptance:.3g}"
        )
    walks = min(_MAX_WALKS, max(8, math.ceil(4.0 / acceptance)))
    while True:
        sampled = sample_sequences(weights, start, goal, horizon, walks, rng)
        kept = np.flatnonzero(sampled.reached_goal)
        if kept.size:
            row = sampled.grasps[kept[0]]
            return tuple(int(g) for g in row[row >= 0])


def object_model(model: LabModel, object_index: int) -> LabModel:
    """Return the lab model restricted to one object (object axis of length 1), counts kept."""
    rows = slice(object_index, object_index + 1)
    return build_lab_model(
        transition_p=model.success[rows],
        feasible=np.ones((1, model.n_grasps), dtype=bool),
        horizon=model.horizon,
        prior_strength=model.prior_strength[rows],
        counts=object_counts(model, object_index)[None],
    )


def population_target(population: HumanPopulation, horizon: int) -> Policy:
    """Return the mean over subjects of their answer policies: what pooled recordings estimate."""
    answers = [answer_policy(subject, horizon) for subject in population.subjects]
    decided = np.sum([a.decided for a in answers], axis=0)
    total = np.sum([a.q for a in answers], axis=0)
    weights = np.divide(total, decided[..., None], out=np.zeros_like(total),
                        where=decided[..., None] > 0)
    return normalize_rows(weights, answers[0].status == ParentSetStatus.TERMINAL)


@dataclass(frozen=True, slots=True)
class PolicyScore:
    """How close a learned policy is to the target (see module docstring)."""

    kl: float
    missing_mass: float
    plan_regret: float
    plan_agreement: float
    normalized_entropy: float


def kl_divergence(
    target: NDArray[np.floating], learned: NDArray[np.floating]
) -> NDArray[np.float64]:
    """Return KL(target || learned) (...) over the last axis, learned floored at KL_FLOOR."""
    positive = target > 0
    ratio = np.divide(target, np.maximum(learned, KL_FLOOR), where=positive,
                      out=np.ones_like(target, dtype=np.float64))
    return np.sum(np.where(positive, target * np.log(ratio), 0.0), axis=-1)


def score_policy(learned: Policy, target: Policy, plans: PlanMeasures) -> PolicyScore:
    """Score a learned policy against the target over the target's decided parent sets.

    With the plan measures of its generated plans (`plan_measures`).
    """
    decided = target.decided
    kl = kl_divergence(target.q[decided], learned.q[decided])
    missing = np.sum(np.where(learned.q[decided] > 0, 0.0, target.q[decided]), axis=-1)
    entropy = entropies(learned.q).normalized[learned.decided]
    return PolicyScore(
        kl=float(kl.mean()) if kl.size else 0.0,
        missing_mass=float(missing.mean()) if missing.size else 0.0,
        plan_regret=plans.regret,
        plan_agreement=plans.agreement,
        normalized_entropy=float(entropy.mean()) if entropy.size else 0.0,
    )


@dataclass(frozen=True, slots=True)
class LearningCurves:
    """Scores after each checkpoint, arrays (strategies, seeds, checkpoints).

    `demonstrations` (checkpoints,) counts the recordings made before each checkpoint (0: the
    prior); `best_plan_change` is the most expected plan changes any next query offers (the stopping
    advice's measure), `best_plan_change_ahead` the same per recording over the next
    LOOKAHEAD_RECORDINGS of each parent set, `expected_plan_agreement` the posterior's
    (`stopping.posterior_plan_agreement`), `changed_plans[w]` the stopping rule's measure: the
    fraction of plans that changed over the last w recordings (`stopping.changed_plans`; NaN before
    w). object_index None: a whole-lab campaign.
    """

    object_index: int | None
    strategies: tuple[str, ...]
    demonstrations: NDArray[np.int64]
    kl: NDArray[np.float64]
    missing_mass: NDArray[np.float64]
    plan_regret: NDArray[np.float64]
    plan_agreement: NDArray[np.float64]
    normalized_entropy: NDArray[np.float64]
    best_plan_change: NDArray[np.float64]
    best_plan_change_ahead: NDArray[np.float64]
    expected_plan_agreement: NDArray[np.float64]
    changed_plans: dict[int, NDArray[np.float64]]

    def demonstrations_to_reach(
        self, level: float, metric: str = "kl"
    ) -> dict[str, float | None]:
        """Per strategy, the recordings after which the seed mean of `metric` drops to `level`.

        The metric falls with learning (kl or plan_regret); linear interpolation between
        checkpoints; None if it never does.
        """
        reached: dict[str, float | None] = {}
        curves = getattr(self, metric).mean(axis=1)
        for name, curve in zip(self.strategies, curves, strict=True):
            reached[name] = first_crossing(self.demonstrations, curve, level)
        return reached


def first_crossing(
    x: NDArray[np.integer], curve: NDArray[np.floating], level: float
) -> float | None:
    """The x at which a curve first drops to `level` (linear interpolation; None: never)."""
    below = np.flatnonzero(curve <= level)
    if not below.size:
        return None
    i = int(below[0])
    if i == 0:
        return float(x[0])
    x0, x1, y0, y1 = x[i - 1], x[i], curve[i - 1], curve[i]
    return float(x0 + (y0 - level) / (y0 - y1) * (x1 - x0))


@dataclass(frozen=True, slots=True)
class _GroundTruth:
    """One simulated population of the objects of a model.

    Its subjects (M, N, N, N), the learning target per object (N, N, N), its decided (start,
    goal) pairs and its choice ratios (`plan_measures.truth_ratios`).
    """

    subjects: tuple[Policy, ...]
    targets: tuple[Policy, ...]
    pairs: tuple[tuple[NDArray[np.int64], NDArray[np.int64]], ...]
    ratios: tuple[NDArray[np.float64], ...]


def _ground_truth(
    base: LabModel, subjects: int, rng: np.random.Generator, population: PopulationSettings,
) -> _GroundTruth:
    """Draw a population for the model's objects and what its plans are scored on."""
    people = human_population(base.prior, base.success, subjects, rng, population)
    target = population_target(people, base.horizon)
    targets = tuple(Policy(target.q[m], target.status[m]) for m in range(base.n_objects))
    pairs = []
    for t in targets:
        starts, goals = np.nonzero(t.decided)
        pairs.append((starts, goals))
    return _GroundTruth(people.subjects, targets, tuple(pairs),
                        tuple(truth_ratios(t) for t in targets))


def _score(learner: LabModel, truth: _GroundTruth) -> tuple[PolicyScore, float, float, float]:
    """The learner's score against the truth, with the plan-change and plan-agreement measures.

    Pooled over the objects' parent sets and pairs: the most plan changes any next query offers,
    after one recording and per recording over the next few (`plan_change_ahead_values`), and the
    expected plan agreement (the stopping rule's measure, `stopping.object_plan_agreement`, pooled
    over the objects' decided pairs).
    """
    scores, best_change, best_ahead, expected, pairs = [], 0.0, 0.0, 0.0, 0
    for m, (starts, goals) in enumerate(truth.pairs):
        chains = object_plans(learner, m)[goals, starts]
        scores.append(plan_scores(chains, goals, truth.ratios[m]))
        belief = object_belief(learner, m)
        best_change = max(best_change, float(plan_change_values(belief).max(initial=0.0)))
        best_ahead = max(best_ahead, float(plan_change_ahead_values(belief).max(initial=0.0)))
        decided = int(belief.decided.sum())
        expected += object_plan_agreement(learner, m) * decided
        pairs += decided
    pooled = np.concatenate(scores)
    plans = PlanMeasures(regret=float(1.0 - pooled.mean()) if pooled.size else 0.0,
                         agreement=float(np.mean(pooled == 1.0)) if pooled.size else 1.0)
    learned = learner.policy("learned")
    target = Policy(np.stack([t.q for t in truth.targets]),
                    np.stack([t.status for t in truth.targets]))
    return (score_policy(learned, target, plans), best_change, best_ahead,
            expected / pairs if pairs else 1.0)


def _learning_run(
    base: LabModel, chosen: Strategy, truth: _GroundTruth, budget: int,
    checkpoints: NDArray[np.int64], rng: np.random.Generator, recorded: Callable[[], None],
) -> list[tuple[PolicyScore, float, float, float, tuple[float, ...]]]:
    """One strategy against one population for `budget` recordings, scored at every checkpoint.

    Subjects take turns, each batch chosen from the model as it stands over all its objects
    (III-B.2); the score at every checkpoint comes with the fraction of plans that changed over each
    of CHANGE_WINDOWS recordings before it (NaN where there is no checkpoint that far back).
    `recorded()` hears of each recording.
    """
    learner, pending, scores, kept = base, [], [], {}

    def checkpoint(done: int) -> tuple[PolicyScore, float, float, float, tuple[float, ...]]:
        """The score, and the fraction of plans changed over each of CHANGE_WINDOWS."""
        kept[done] = learner
        changed = []
        for window in CHANGE_WINDOWS:
            earlier = kept.get(done - window)
            if earlier is None:
                changed.append(math.nan)
                continue
            counted = [changed_plans(learner, earlier, m) for m in range(base.n_objects)]
            pairs = sum(n for _, n in counted)
            changed.append(sum(c for c, _ in counted) / pairs if pairs else 0.0)
        return (*_score(learner, truth), tuple(changed))

    for done in range(budget):
        if done in checkpoints:
            scores.append(checkpoint(done))
        if not pending:
            pending = chosen.select(learner, rng, min(chosen.batch, budget - done))
        m, start, goal = pending.pop(0)
        subject = truth.subjects[done % len(truth.subjects)]
        answer = demonstrate(subject, m, start, goal, base.horizon, rng)
        learner = learner.with_observations(m, observations(answer, base.horizon))
        recorded()
    scores.append(checkpoint(budget))  # the budget is the last checkpoint
    return scores


def _campaign_model(model: LabModel, object_index: int | None) -> LabModel:
    """The model a run learns: one object (`object_model`), or every object (a campaign)."""
    return model if object_index is None else object_model(model, object_index)


def run_learning_loop(
    model: LabModel,
    *,
    object_index: int | None,
    strategies: Sequence[Strategy],
    budget: int,
    subjects: int,
    seeds: int,
    rng: np.random.Generator,
    population: PopulationSettings = PopulationSettings(),
    checkpoint_every: int = 10,
    progress: Callable[[int, int], None] | None = None,
) -> LearningCurves:
    """Run every strategy for `budget` recordings against `seeds` populations; return the curves.

    One object's recordings, or with object_index None the whole lab's (the strategy picking the
    object too), against `seeds` simulated populations of `subjects` (the same populations for every
    strategy).

    Recordings go to subjects in turn; a checkpoint is scored every `checkpoint_every` recordings
    and at the end. `progress(done, total)` is told the recordings made so far over all runs.
    """
    if budget < 1 or seeds < 1 or checkpoint_every < 1:
        raise ValueError("budget, seeds and checkpoint_every must be >= 1")
    base = _campaign_model(model, object_index)
    if not base.prior.decided.any():
        raise ValueError("the object has no parent set to query")
    checkpoints = np.unique(np.r_[np.arange(0, budget, checkpoint_every), budget])
    runs = _all_runs(base, strategies, budget, subjects, seeds, rng, population, checkpoints,
                     _counter(len(strategies) * seeds * budget, progress))
    names = [field.name for field in fields(PolicyScore)]
    scores = {name: np.array([[[getattr(score, name) for score, *_ in run] for run in by_seed]
                              for by_seed in runs]) for name in names}
    return LearningCurves(
        object_index=object_index,
        strategies=tuple(chosen.name for chosen in strategies),
        demonstrations=checkpoints.astype(np.int64),
        best_plan_change=np.array([[[point[1] for point in run] for run in by_seed]
                                   for by_seed in runs]),
        best_plan_change_ahead=np.array([[[point[2] for point in run] for run in by_seed]
                                         for by_seed in runs]),
        expected_plan_agreement=np.array([[[point[3] for point in run] for run in by_seed]
                                          for by_seed in runs]),
        changed_plans={window: np.array([[[point[4][w] for point in run] for run in by_seed]
                                         for by_seed in runs])
                       for w, window in enumerate(CHANGE_WINDOWS)},
        **scores,
    )


def _counter(total: int, progress: Callable[[int, int], None] | None) -> Callable[[], None]:
    """A callback counting recordings and telling `progress(done, total)`."""
    done = 0

    def recorded() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    return recorded


def _all_runs(
    base: LabModel, strategies: Sequence[Strategy], budget: int, subjects: int, seeds: int,
    rng: np.random.Generator, population: PopulationSettings, checkpoints: NDArray[np.int64],
    recorded: Callable[[], None],
) -> list[list[list[tuple[PolicyScore, float, float, float, tuple[float, ...]]]]]:
    """The scores [strategy][seed][checkpoint] of every strategy against every population.

    Each seed's population and loop randomness are shared by the strategies (paired
    comparisons).
    """
    runs: list[list[list[tuple[PolicyScore, float, float, float, tuple[float, ...]]]]] = [
        [] for _ in strategies]
    for seed_rng in rng.spawn(seeds):
        truth = _ground_truth(base, subjects, seed_rng, population)
        loop_seed = int(seed_rng.integers(2**63))
        for s, chosen in enumerate(strategies):
            runs[s].append(_learning_run(base, chosen, truth, budget, checkpoints,
                                         np.random.default_rng(loop_seed), recorded))
    return runs
