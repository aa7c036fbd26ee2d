"""Query strategies for active learning: which parent sets to record next (III-B.2).

A query is a parent set (start, goal) of one object; a strategy scores every DECIDED parent set
of the object and a batch is its k best distinct ones (the paper recorded a batch of 20). The
measures it scores with are in `scores`; this module picks from them.

- ``entropy``: the paper's normalised entropy H' of the learned policy (eqs. 18-19).
- ``random``: uniform over the decided parent sets (baseline).
- ``expected-kl``: Tong & Koller's risk reduction for the queried parent set's Dirichlet
  posterior (eq. 17), in closed form (`expected_kl_reduction`).
- ``expected-kl-path``: the same reduction summed over every parent set the recorded sequence
  is expected to pass through (a demonstration updates all of them, paper IV).

H' measures how spread the humans' choice is, which more recordings do not shrink; the expected
KL reduction measures how much one more recording is expected to move the estimate, which falls
like (K - 1) / (2 (h_i + N_i)^2) as a parent set is recorded.

Aimed at plans (the generated plan takes each parent set's most probable move):
- ``margin``: minus the gap q1 - q2 between a parent set's two most probable moves under the
  learned policy (`margins`): where the generated plan's choice is least sure.
- ``expected-plan-change``: the expected number of the object's generated plans whose choice
  flips after one more recording of the query, over the parent sets it passes through
  (`expected_plan_changes`, `path_gain`); ties (all queries at 0 once no single recording can
  flip a plan's move) go to the expected-kl-path value.

``batch-X`` takes the top k of X at once (as the paper's batch of 20); ``joint-X`` chooses the k
jointly: greedily, each next query scored as if the ones already chosen had been recorded with
their expected transitions (`ObjectBelief.after`), so k stations do not all ask what one
recording would settle.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from app.model.active.entropy import OrderedParentSets, entropies
from app.model.active.scores import (
    dirichlet_parameters,
    expected_kl_reduction,
    expected_plan_changes,
    expected_visits,
    margins,
    object_plans,
    overtaking_moves,
    path_gain,
    plan_traffic,
)
from app.model.lab import LabModel, PolicyName
from app.model.planning.table import without_holds

#: Values (N, N), axes start, goal, of every query of one object's belief (0 where not decided).
BeliefScorer = Callable[["ObjectBelief"], NDArray[np.float64]]


@dataclass(frozen=True, slots=True)
class ObjectBelief:
    """What the strategies aimed at plans know of one object.

    The Dirichlet parameters alpha (N, N, N), axes state, goal, action (eq. 17), the decided
    parent sets (N, N), the horizon D and the moves of the generated plans (`plan_traffic`, (N,
    N, N); None when not needed).
    """

    alpha: NDArray[np.float64]
    decided: NDArray[np.bool_]
    horizon: int
    traffic: NDArray[np.float64] | None = None

    @property
    def q(self) -> NDArray[np.float64]:
        """The posterior mean alpha / sum alpha (eq. 17), 0 where not decided."""
        total = self.alpha.sum(axis=-1, keepdims=True)
        keep = (total > 0) & self.decided[..., None]
        return np.divide(self.alpha, total, out=np.zeros_like(self.alpha), where=keep)

    def of_goal(self, goal: int) -> ObjectBelief:
        """The belief restricted to one goal: arrays (N, 1, N) and (N, 1), the goal axis kept."""
        part = slice(goal, goal + 1)
        return replace(self, alpha=self.alpha[:, part], decided=self.decided[:, part],
                       traffic=None if self.traffic is None else self.traffic[:, part])

    def after(self, start: int, goal: int) -> ObjectBelief:
        """The belief as if (start, goal) had been recorded with its expected transitions.

        The expected visits v(i) (`expected_visits`) times q(j | i, goal) added to alpha[:,
        goal] (holds excluded: a demonstration never records one). The plans stay: they
        change only with real recordings.
        """
        q = without_holds(self.q[:, goal, :])
        alpha = self.alpha.copy()
        alpha[:, goal, :] += expected_visits(q, start, goal, self.horizon)[:, None] * q
        return replace(self, alpha=alpha)


def object_belief(
    model: LabModel, object_index: int, *, plans: bool = True, policy: PolicyName = "learned"
) -> ObjectBelief:
    """The belief of one object of the model under a policy.

    Its Dirichlet parameters, decided sets and (unless `plans` is False) its plans' traffic
    (kept with the model).
    """
    return model.derived(object_index, ("belief", plans, policy),
                         lambda: _object_belief(model, object_index, plans, policy))


def _object_belief(
    model: LabModel, object_index: int, plans: bool, policy: PolicyName
) -> ObjectBelief:
    """`object_belief`, computed."""
    decided = model.object_policy(policy, object_index).decided
    traffic = plan_traffic(object_plans(model, object_index, policy), decided) if plans else None
    return ObjectBelief(alpha=dirichlet_parameters(model, object_index, policy), decided=decided,
                        horizon=model.horizon, traffic=traffic)


def kl_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected KL reduction (nats) of one more observation of each parent set itself."""
    return np.where(belief.decided, expected_kl_reduction(belief.alpha), 0.0)


def kl_path_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected KL reduction (nats) of recording each query, over its parent sets (`path_gain`)."""
    return np.where(belief.decided, path_gain(belief.q, kl_values(belief), belief.horizon), 0.0)


def plan_change_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected number of generated plans whose choice flips after one recording of each query.

    `expected_plan_changes` of every parent set, summed along the recording (`path_gain`).
    """
    if belief.traffic is None:
        raise ValueError("this belief was built without the plans' traffic")
    flips = np.zeros(belief.decided.shape)
    decided = belief.decided
    flips[decided] = expected_plan_changes(belief.alpha[decided], belief.traffic[decided])
    return np.where(belief.decided, path_gain(belief.q, flips, belief.horizon), 0.0)


#: Recordings of a parent set `plan_change_ahead_values` looks ahead over.
LOOKAHEAD_RECORDINGS = 10


def plan_change_ahead_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected plan changes per recording over the next L = LOOKAHEAD_RECORDINGS recordings.

    Per parent set: sum_c traffic_c O_c / L (`overtaking_moves`, the moves L observations put above
    the plans' move c), summed along a recording of each query (`path_gain`). Where plans may yet
    change, not only where a single recording changes them; L = 1 is `plan_change_values`.
    """
    if belief.traffic is None:
        raise ValueError("this belief was built without the plans' traffic")
    changes = np.zeros(belief.decided.shape)
    decided = belief.decided
    changes[decided] = overtaking_moves(belief.alpha[decided], belief.traffic[decided],
                                        LOOKAHEAD_RECORDINGS) / LOOKAHEAD_RECORDINGS
    return np.where(decided, path_gain(belief.q, changes, belief.horizon), 0.0)


def _entropy_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """H' (eq. 19) of the policy, ties to the higher H (eq. 18): the paper's ranking."""
    values = entropies(model.object_policy(policy, object_index).q)
    return values.normalized, values.entropy


def _random_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Uniform random values (a random batch)."""
    n = model.n_grasps
    return rng.random((n, n)), np.zeros((n, n))


def _margin_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Minus the margin q1 - q2 of the policy (`margins`): the least sure choice first."""
    chosen = model.object_policy(policy, object_index)
    return -margins(chosen.q), np.zeros(chosen.decided.shape)


#: Strategies that look at the learned policy only: (primary, tie-breaking) values (N, N).
_POLICY_VALUES: dict[str, Callable[[LabModel, int, np.random.Generator, PolicyName],
                                   tuple[NDArray[np.float64], NDArray[np.float64]]]] = {
    "entropy": _entropy_values,
    "random": _random_values,
    "margin": _margin_values,
}

#: The strategies that score a belief, so that a batch of them can be chosen jointly.
BELIEF_SCORERS: dict[str, BeliefScorer] = {
    "expected-kl": kl_values,
    "expected-kl-path": kl_path_values,
    "expected-plan-change": plan_change_values,
    "expected-plan-change-ahead": plan_change_ahead_values,
}

#: Tie-breaking values of belief strategies: expected plan changes are 0 for every query once
#: no recording can flip a plan's move, and would then ask the first query forever.
_BELIEF_TIES: dict[str, BeliefScorer] = {"expected-plan-change": kl_path_values,
                                         "expected-plan-change-ahead": kl_path_values}

#: The belief strategies that need the plans' traffic.
PLAN_STRATEGIES = frozenset({"expected-plan-change", "expected-plan-change-ahead"})

#: The one-at-a-time strategies.
BASE_STRATEGIES: tuple[str, ...] = (*_POLICY_VALUES, *BELIEF_SCORERS)

#: Pending queries per object: leased to a station, or already in the batch being chosen.
Pending = Mapping[int, Sequence[tuple[int, int]]]


@dataclass(frozen=True, slots=True)
class RankedQueries(OrderedParentSets):
    """Queries of a lab, best first, with each one's value under the strategy.

    Values (K,) comparable across objects (H', -margin, nats or plan changes).
    """

    score: NDArray[np.float64]


def _beliefs(
    model: LabModel, objects: Sequence[int], pending: Pending, name: str,
    policy: PolicyName = "learned",
) -> dict[int, ObjectBelief]:
    """Each object's belief for strategy `name` after its pending queries (`ObjectBelief.after`)."""
    beliefs = {}
    for m in objects:
        belief = object_belief(model, m, plans=name in PLAN_STRATEGIES, policy=policy)
        for start, goal in pending.get(m, ()):
            belief = belief.after(start, goal)
        beliefs[m] = belief
    return beliefs


def rank_queries(
    model: LabModel, name: str, rng: np.random.Generator, *,
    objects: Sequence[int] | None = None, pending: Pending | None = None,
    policy: PolicyName = "learned",
) -> RankedQueries:
    """Every decided parent set that is not pending, best first by the strategy `name`.

    Over the objects (default: all), by the value of the one-at-a-time strategy under the policy
    (belief strategies: after the pending queries); ties by the tie-breaking value (entropy: H),
    then object, state and goal ascending.
    """
    if name not in BASE_STRATEGIES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(BASE_STRATEGIES)}")
    objects = range(model.n_objects) if objects is None else objects
    pending = pending or {}
    beliefs = _beliefs(model, objects, pending, name, policy) if name in BELIEF_SCORERS else {}
    parts = []
    for m in objects:
        decided = model.object_policy(policy, m).decided.copy()
        for start, goal in pending.get(m, ()):
            decided[start, goal] = False
        if name in BELIEF_SCORERS and not pending.get(m):
            # Kept with the model: the next request of the same revision ranks by lookup.
            primary, secondary = model.derived(m, ("values", name, policy),
                                               lambda m=m: belief_values(name, beliefs[m]))
        elif name in BELIEF_SCORERS:
            primary, secondary = belief_values(name, beliefs[m])
        else:
            primary, secondary = _POLICY_VALUES[name](model, m, rng, policy)
        states, goals = np.nonzero(decided)
        parts.append((np.full(len(states), m), states, goals, primary[states, goals],
                      secondary[states, goals]))
    m, states, goals, primary, secondary = (np.concatenate(column) for column in zip(*parts))
    order = np.lexsort((goals, states, m, -secondary, -primary))
    return RankedQueries(m[order].astype(np.int64), states[order].astype(np.int64),
                         goals[order].astype(np.int64), primary[order].astype(np.float64))


def belief_values(
    name: str, belief: ObjectBelief
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The (primary, tie-breaking) values (N, N) of the belief strategy `name`."""
    tie = _BELIEF_TIES.get(name)
    return (BELIEF_SCORERS[name](belief),
            tie(belief) if tie is not None else np.zeros(belief.decided.shape))


def joint_queries(
    beliefs: Mapping[int, ObjectBelief], name: str, k: int, pending: Pending | None = None,
) -> list[tuple[int, int, int]]:
    """Return up to k distinct (object, state, goal) chosen jointly.

    Greedily, each the best by the belief strategy `name` (`belief_values`) of the beliefs after
    the `pending` queries and the ones already chosen (`ObjectBelief.after`); ties by object,
    state, goal ascending.
    """
    if k < 1:
        raise ValueError("batch size must be >= 1")
    pending = pending or {}
    beliefs, taken, values = dict(beliefs), {}, {}
    for m, belief in beliefs.items():
        taken[m] = np.zeros_like(belief.decided)
        for start, goal in pending.get(m, ()):
            belief = belief.after(start, goal)
            taken[m][start, goal] = True
        beliefs[m] = belief
        values[m] = tuple(v.copy() for v in belief_values(name, belief))

    def best_of(m: int) -> tuple[float, float, int, int, int] | None:
        """The best free query of object m as a sort key (higher first) with its indices."""
        primary, secondary = values[m]
        states, goals = np.nonzero(beliefs[m].decided & ~taken[m])
        if not states.size:
            return None
        i = np.lexsort((goals, states, -secondary[states, goals], -primary[states, goals]))[0]
        state, goal = int(states[i]), int(goals[i])
        return float(primary[state, goal]), float(secondary[state, goal]), -m, state, goal

    candidates = {m: best_of(m) for m in beliefs}
    chosen: list[tuple[int, int, int]] = []
    while len(chosen) < k:
        found = [c for c in candidates.values() if c is not None]
        if not found:
            break
        _, _, negative_m, state, goal = max(found, key=lambda c: c[:3])
        m = -negative_m
        chosen.append((m, state, goal))
        taken[m][state, goal] = True
        beliefs[m] = beliefs[m].after(state, goal)
        # A recording of (state, goal) changes alpha of that goal only, and every value of a
        # query depends on its own goal's parent sets alone.
        for column, updated in zip(values[m], belief_values(name, beliefs[m].of_goal(goal)),
                                   strict=True):
            column[:, goal] = updated[:, 0]
        candidates[m] = best_of(m)
    return chosen


@dataclass(frozen=True, slots=True)
class Strategy:
    """A named query strategy: its ranking, its batch size, and whether a batch is chosen jointly.

    Its one-at-a-time ranking (`base`), how many distinct queries it picks at a time, and whether a
    batch is chosen jointly (``joint-``) or as the top k.
    """

    name: str
    base: str
    batch: int = 1
    joint: bool = False

    def select(
        self, model: LabModel, rng: np.random.Generator, k: int | None = None, *,
        objects: Sequence[int] | None = None, pending: Pending | None = None,
    ) -> list[tuple[int, int, int]]:
        """The next batch (k, default self.batch) of distinct queries, none of them pending.

        (object, state, goal) queries of the objects (default: all).
        """
        size = self.batch if k is None else k
        if size < 1:
            raise ValueError("batch size must be >= 1")
        if self.joint:
            objects = range(model.n_objects) if objects is None else objects
            return joint_queries(_beliefs(model, objects, {}, self.base), self.base, size,
                                 pending)
        return rank_queries(model, self.base, rng, objects=objects, pending=pending).first(size)


#: Batch size of the paper's experiment (IV: the 20 highest-entropy parent sets).
PAPER_BATCH = 20

STRATEGY_NAMES: tuple[str, ...] = (BASE_STRATEGIES
                                   + tuple(f"batch-{name}" for name in BASE_STRATEGIES)
                                   + tuple(f"joint-{name}" for name in BELIEF_SCORERS))


#: The strategies a lab's Record queue can use (`query_strategy` setting): all but random.
QueryStrategy = Literal["entropy", "margin", "expected-kl", "expected-kl-path",
                        "expected-plan-change", "expected-plan-change-ahead"]
QUEUE_STRATEGIES: tuple[QueryStrategy, ...] = get_args(QueryStrategy)

#: The queue's strategy when the lab has not chosen one (from the simulations:
#: docs/learning.md).
DEFAULT_QUEUE_STRATEGY: QueryStrategy = "expected-plan-change-ahead"


def queue_strategy(name: str, batch: int = 1) -> Strategy:
    """The queue's strategy `name` choosing `batch` queries, as k stations are given them.

    Jointly where the strategy scores a belief (``joint-``), else its top k.
    """
    if name not in QUEUE_STRATEGIES:
        raise ValueError(f"unknown query strategy {name!r}; choose one of "
                         f"{', '.join(QUEUE_STRATEGIES)}")
    return strategy(f"joint-{name}" if name in BELIEF_SCORERS else f"batch-{name}", batch)


def strategy(name: str, batch: int = PAPER_BATCH) -> Strategy:
    """The strategy called `name`; ``batch-X`` and ``joint-X`` choose `batch` queries at a time.

    ``batch-X`` is X choosing its top `batch` queries, ``joint-X`` X choosing `batch` queries
    jointly (`joint_queries`).
    """
    if name not in STRATEGY_NAMES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(STRATEGY_NAMES)}")
    base = name.removeprefix("batch-").removeprefix("joint-")
    return Strategy(name=name, base=base, batch=batch if name != base else 1,
                    joint=name.startswith("joint-"))
