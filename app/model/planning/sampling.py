"""Grasp sequences sampled from a policy, and ranked by a plan order's score."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.planning.kbest import SliceRows
from app.model.planning.table import PlanOrder


@dataclass(frozen=True, slots=True)
class SampledSequences:
    """n sampled chains: grasps (n, D + 1) padded with -1, and whether each reached the goal.

    The goal is reached within the horizon; the padding follows the end.
    """

    grasps: NDArray[np.int64]
    reached_goal: NDArray[np.bool_]

    def chains(self) -> list[tuple[int, ...]]:
        """Return each sampled chain without its padding."""
        return [tuple(int(g) for g in row if g >= 0) for row in self.grasps]


def sample_sequences(
    weights: NDArray[np.floating],
    start: int,
    goal: int,
    horizon: int,
    n: int,
    rng: np.random.Generator,
) -> SampledSequences:
    """Sample n human-like chains from the stochastic policy (rows of `weights`), all at once.

    A chain stops at the goal, at a grasp whose row has no distribution, or after `horizon`
    moves. weights : (N, N) q(j | i, goal, object).
    """
    moves = np.array(weights, dtype=np.float64)
    np.fill_diagonal(moves, 0.0)
    cumulative = np.cumsum(moves, axis=1)
    totals = cumulative[:, -1]
    grasps = np.full((n, horizon + 1), -1, dtype=np.int64)
    grasps[:, 0] = start
    current = np.full(n, start, dtype=np.int64)
    active = np.full(n, start != goal)
    for step in range(1, horizon + 1):
        active &= totals[current] > 0
        if not active.any():
            break
        draws = rng.random(n) * totals[current]
        rows = cumulative[current]
        chosen = np.minimum((rows <= draws[:, None]).sum(axis=1), moves.shape[1] - 1)
        current = np.where(active, chosen, current)
        grasps[active, step] = current[active]
        active &= current != goal
    return SampledSequences(grasps=grasps, reached_goal=current == goal)


#: The PlannedSequence number each order ranks chains by.
_ORDER_SCORE = {"policy": "choice_score", "success": "success_probability",
                "likelihood": "policy_probability"}


def ranked_samples(
    sampled: SampledSequences,
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    order: PlanOrder,
) -> list[tuple[int, ...]]:
    """The sampled chains sorted by an order's score, highest first, goal-reaching ones first.

    Those that reached the goal come before the others; equal scores keep the order they were drawn
    in.
    """
    rows = SliceRows(weights, success)
    chains = sampled.chains()
    score = _ORDER_SCORE[order]

    def key(index: int) -> tuple[bool, float]:
        if not sampled.reached_goal[index]:
            return True, 0.0
        return False, -getattr(rows.score(chains[index]), score)

    return [chains[index] for index in sorted(range(len(chains)), key=key)]
