"""The paper's own procedure, written straightforwardly: slow, obviously correct.

III-A.2: "For every set of parents (S_t, T, O), we try every feasible chain of actions (13), and
compute the Q". These loops over parent sets and chains are the oracle the vectorised model is
tested against and the baseline the benchmarks measure it against. Never use them in a service.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from app.model.policy import ParentSetStatus


def chains(n_grasps: int, start: int, goal: int, max_moves: int) -> list[tuple[int, ...]]:
    """Every simple chain start -> ... -> goal with 1..max_moves moves, visiting goal once."""
    middle = [g for g in range(n_grasps) if g not in (start, goal)]
    found = []
    for moves in range(1, max_moves + 1):
        for inner in itertools.permutations(middle, moves - 1):
            found.append((start, *inner, goal))
    return found


def chain_product(matrix: NDArray[np.floating], chain: tuple[int, ...]) -> float:
    """Product of matrix[a, b] along the chain (eq. 13 when matrix is P)."""
    return math.prod(float(matrix[a, b]) for a, b in zip(chain, chain[1:]))


def best_chain_value(success: NDArray[np.floating], start: int, goal: int, max_moves: int) -> float:
    """max over feasible chains of the product of p: V_{max_moves}(start -> goal) (eq. 13)."""
    if start == goal:
        return 1.0
    candidates = chains(success.shape[0], start, goal, max_moves)
    return max((chain_product(success, c) for c in candidates), default=0.0)


def action_values(success: NDArray[np.floating], horizon: int) -> NDArray[np.float64]:
    """Q[m, i, f, j] = p_ijm * V_{D-1}(j -> f) by enumerating chains for every parent set."""
    n_objects, n_grasps, _ = success.shape
    q = np.zeros((n_objects, n_grasps, n_grasps, n_grasps))
    for m, i, f, j in itertools.product(range(n_objects), *[range(n_grasps)] * 3):
        if j != i:
            q[m, i, f, j] = success[m, i, j] * best_chain_value(success[m], j, f, horizon - 1)
    return q


def initial_policy(
    success: NDArray[np.floating], horizon: int
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """q0 and parent-set status by normalising Q over actions, one parent set at a time (eq. 16)."""
    value = action_values(success, horizon)
    n_objects, n_grasps = success.shape[:2]
    q = np.zeros_like(value)
    status = np.zeros((n_objects, n_grasps, n_grasps), dtype=np.int8)
    for m, i, f in itertools.product(range(n_objects), range(n_grasps), range(n_grasps)):
        total = value[m, i, f].sum()
        if i == f:
            status[m, i, f] = ParentSetStatus.TERMINAL
        elif total == 0:
            status[m, i, f] = ParentSetStatus.UNREACHABLE
        else:
            status[m, i, f] = ParentSetStatus.DECIDED
            q[m, i, f] = value[m, i, f] / total
    return q, status
