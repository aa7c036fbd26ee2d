"""How learning changed the policy.

The entropy histograms of Fig. 8 and the changed plans of Fig. 9 (paper IV).

Fig. 8 shows, for one object, the histogram of H' (eq. 19) over parent sets before and after
learning, and of their difference Delta = H'_initial - H'_learned (negative where learning
raised the entropy, as for the three sets whose single action was joined by another). Fig. 9
shows a sequence whose generation changed through learning; `changed_best_plans` finds every
(start, goal) whose generated sequence differs between the two policies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.planning.table import PlannedSequence, plan_table

#: |Delta| at or below this counts as unchanged (float noise of eq. 17's update).
UNCHANGED_TOLERANCE = 1e-9
_NICE_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0)


@dataclass(frozen=True, slots=True)
class EntropyHistograms:
    """Counts of parent sets per bin of H' before and after learning, and of Delta.

    H' bins have edges (B + 1,) on [0, 1]; Delta is over the changed parent sets (symmetric
    difference_edges).
    """

    edges: NDArray[np.float64]
    initial: NDArray[np.int64]
    learned: NDArray[np.int64]
    difference_edges: NDArray[np.float64]
    difference: NDArray[np.int64]
    parent_sets: int
    changed: int
    increased: int


def _nice_limit(value: float) -> float:
    """The smallest of 0.01, 0.02, 0.05, ..., 1 that is at least value (1 above)."""
    return next((step for step in _NICE_STEPS if value <= step + 1e-12), 1.0)


def entropy_histograms(
    initial: NDArray[np.floating], learned: NDArray[np.floating], bins: int = 10
) -> EntropyHistograms:
    """The histograms of Fig. 8, `bins` bins each, from H' (K,) under the initial and learned q.

    Delta's range is the nearest nice bound of max |Delta|, so small changes stay visible.
    """
    if bins < 1:
        raise ValueError("bins must be >= 1")
    initial = np.asarray(initial, dtype=np.float64)
    learned = np.asarray(learned, dtype=np.float64)
    if initial.shape != learned.shape or initial.ndim != 1:
        raise ValueError(f"need two (K,) arrays, got {initial.shape} and {learned.shape}")
    edges = np.linspace(0.0, 1.0, bins + 1)
    delta = initial - learned
    moved = delta[np.abs(delta) > UNCHANGED_TOLERANCE]
    limit = _nice_limit(float(np.abs(moved).max())) if moved.size else 1.0
    difference_edges = np.linspace(-limit, limit, bins + 1)
    return EntropyHistograms(
        edges=edges,
        initial=np.histogram(initial, edges)[0],
        learned=np.histogram(learned, edges)[0],
        difference_edges=difference_edges,
        difference=np.histogram(moved, difference_edges)[0],
        parent_sets=int(initial.size),
        changed=int(moved.size),
        increased=int((moved < 0).sum()),
    )


@dataclass(frozen=True, slots=True)
class ChangedPlan:
    """A (start, goal) pair, in indices, whose generated sequence differs after learning."""

    start: int
    goal: int
    initial: PlannedSequence | None
    learned: PlannedSequence | None


def changed_best_plans(
    initial_q: NDArray[np.floating], learned_q: NDArray[np.floating],
    success: NDArray[np.floating], horizon: int,
    learned_success: NDArray[np.floating] | None = None,
) -> list[ChangedPlan]:
    """The (start, goal) pairs of one object whose generated sequence changed, by goal then start.

    Given one object's policies q (N, N, N) (axes state, goal, action) and P (N, N) (or P before and
    `learned_success` after, as an expert override changes it); the sequence as II-D generates it
    (`planning.generated_chains`).

    With one P, only goals whose policy slice changed can change a plan: eq. 17 leaves every
    parent set without counts at its prior. Ties between equally probable moves are broken by
    the same rules in both policies, so float noise never shows as a change."""
    n_grasps = initial_q.shape[0]
    after_success = success if learned_success is None else learned_success
    same_success = np.array_equal(success, after_success)
    goals = [f for f in range(n_grasps)
             if not (same_success and np.array_equal(initial_q[:, f, :], learned_q[:, f, :]))]
    if not goals:
        return []
    slices = np.array(goals)
    before = plan_table(np.swapaxes(initial_q, 0, 1)[slices],
                        np.broadcast_to(success, (len(goals), n_grasps, n_grasps)), slices, horizon)
    after = plan_table(np.swapaxes(learned_q, 0, 1)[slices],
                       np.broadcast_to(after_success, (len(goals), n_grasps, n_grasps)), slices,
                       horizon)
    changed = []
    for index, goal in enumerate(goals):
        for start in range(n_grasps):
            if start == goal:
                continue
            old, new = before.best(index, start), after.best(index, start)
            if (old and old.grasps) != (new and new.grasps):
                changed.append(ChangedPlan(start, goal, old, new))
    return changed


@dataclass(frozen=True, slots=True)
class ChangedParentSets:
    """The parent sets (K,) whose distribution over moves changed, as indices.

    State, goal, the largest change of any q, and the most probable move before and after (-1:
    none).
    """

    state: NDArray[np.int64]
    goal: NDArray[np.int64]
    shift: NDArray[np.float64]
    action_before: NDArray[np.int64]
    action_after: NDArray[np.int64]


def changed_parent_sets(
    before_q: NDArray[np.floating], after_q: NDArray[np.floating],
) -> ChangedParentSets:
    """The parent sets whose q moved by more than UNCHANGED_TOLERANCE, largest change first.

    Given one object's q (N, N, N) (axes state, goal, action) before and after a change of the model
    (eq. 15: the policy the change gives).
    """
    shift = np.abs(np.asarray(after_q, dtype=np.float64) - before_q).max(axis=2)
    state, goal = np.nonzero(shift > UNCHANGED_TOLERANCE)
    order = np.lexsort((state, goal, -shift[state, goal]))
    state, goal = state[order], goal[order]

    def favourite(q: NDArray[np.floating]) -> NDArray[np.int64]:
        rows = np.asarray(q)[state, goal]
        return np.where(rows.max(axis=1, initial=0.0) > 0, rows.argmax(axis=1), -1)

    return ChangedParentSets(state=state, goal=goal, shift=shift[state, goal],
                             action_before=favourite(before_q), action_after=favourite(after_q))


def ranked_by_shift(plans: list[ChangedPlan]) -> list[ChangedPlan]:
    """Changed plans, the largest change of best policy probability first.

    A plan that appeared or vanished counts as the full probability.
    """
    def shift(plan: ChangedPlan) -> float:
        before = plan.initial.policy_probability if plan.initial else 0.0
        after = plan.learned.policy_probability if plan.learned else 0.0
        return abs(math.log(after) - math.log(before)) if before and after else math.inf
    return sorted(plans, key=lambda plan: (-shift(plan), plan.goal, plan.start))
