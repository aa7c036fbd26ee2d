"""Planning grasp sequences with a stochastic policy (paper II-D, IV).

For one (goal, object) the policy is an N x N matrix W[i, j] = q(j | i, goal, object). A plan is a
simple chain start = s_0 -> ... -> s_L = goal with L <= D transitions; its policy probability is
the product of W along it, its success probability the product of P (eq. 13). The k best chains
are found exactly by best-first search with an admissible bound: the best product reachable from
a grasp within the remaining steps, itself a max-product dynamic programme. Replanning from an
intermediate grasp is a plan from there.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class PlannedSequence:
    """A chain of grasp indices from start to goal and its two probabilities."""

    grasps: tuple[int, ...]
    policy_probability: float
    success_probability: float


def _bounds(weights: NDArray[np.floating], goal: int, horizon: int) -> NDArray[np.float64]:
    """Return U (D + 1, N): U[r, i] = best product of weights from i to goal within r moves,
    over walks (an upper bound for simple chains). U[r, goal] = 1: the goal is terminal."""
    n_grasps = weights.shape[0]
    bounds = np.zeros((horizon + 1, n_grasps), dtype=np.float64)
    bounds[:, goal] = 1.0
    moves = np.array(weights, dtype=np.float64)
    np.fill_diagonal(moves, 0.0)
    for remaining in range(1, horizon + 1):
        best = np.max(moves * bounds[remaining - 1][None, :], axis=1)
        bounds[remaining] = np.maximum(best, bounds[remaining - 1])
        bounds[remaining, goal] = 1.0
    return bounds


def best_sequences(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    start: int,
    goal: int,
    horizon: int,
    k: int = 1,
) -> list[PlannedSequence]:
    """Return up to k simple chains start -> goal of at most `horizon` moves with the highest
    product of `weights`, best first (ties: fewer grasps, then lexicographic); [] if none.

    weights : (N, N) q(j | i, goal, object) for this goal and object.
    success : (N, N) P[object] for the success probability of each chain.
    start == goal gives the one-grasp chain.
    """
    if k < 1:
        raise ValueError("k must be >= 1")
    if start == goal:
        return [PlannedSequence((start,), 1.0, 1.0)]
    moves = np.array(weights, dtype=np.float64)
    np.fill_diagonal(moves, 0.0)
    bounds = _bounds(moves, goal, horizon)
    successors = [np.flatnonzero(row > 0) for row in moves]
    # Heap entries: (-(probability so far * bound), length, chain, probability so far).
    frontier: list[tuple[float, int, tuple[int, ...], float]] = []
    if bounds[horizon, start] > 0:
        frontier.append((-bounds[horizon, start], 1, (start,), 1.0))
    found: list[PlannedSequence] = []
    while frontier and len(found) < k:
        _, _, chain, probability = heapq.heappop(frontier)
        here = chain[-1]
        if here == goal:
            found.append(PlannedSequence(chain, probability, _chain_product(success, chain)))
            continue
        remaining = horizon - (len(chain) - 1) - 1
        for nxt in successors[here]:
            nxt = int(nxt)
            if nxt in chain:
                continue
            reach = bounds[remaining, nxt]
            if reach <= 0:
                continue
            extended = probability * moves[here, nxt]
            heapq.heappush(frontier, (-extended * reach, len(chain) + 1, chain + (nxt,), extended))
    return found


def _chain_product(matrix: NDArray[np.floating], chain: tuple[int, ...]) -> float:
    """Return the product of matrix[a, b] over consecutive grasps of the chain."""
    steps = np.asarray(chain)
    return float(np.prod(matrix[steps[:-1], steps[1:]]))


@dataclass(frozen=True, slots=True)
class SampledSequences:
    """n sampled chains: grasps (n, D + 1) padded with -1 after the end, and whether each
    reached the goal within the horizon."""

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
