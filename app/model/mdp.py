"""The object-dependent finite-horizon MDP of grasp transitions (paper II-A, II-B).

States are the N grasps plus an absorbing null state phi; action a_ij drives grasp i to j.
Eqs. 4-11 collapse the transition model to one success probability per (object, from, to):

    P[m, i, j] = p_ijm   (eq. 10; failure, 1 - p_ijm, ends in phi, eq. 11)
    P[m, i, i] = 1       (eqs. 8-9: a hold never fails)

Any other action from g_i, and everything from phi, ends in (or stays in) phi (eqs. 4-7), so
phi never needs an explicit row: its value is 0 for every goal. With the reward only at the last
step (R_D(g_f) = 1, eq. 12) the value of a feasible chain is the product of p along it (eq. 13),
and the best value is a max-product dynamic programme over whole (object, state, goal) arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Horizon D of the paper (II-A): at most D transitions, i.e. at most D + 1 grasps.
DEFAULT_HORIZON = 5


def success_tensor(
    transition_p: NDArray[np.floating], feasible: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Given expert success probabilities and per-object grasp feasibility, return P (eqs. 8-11).

    transition_p : (N, N) or (M, N, N) float, p_ij (object independent) or p_ijm; diagonal ignored.
    feasible : (M, N) bool, feasible[m, i] is False when grasp i is impossible for object m
        (III-A.1: any transition into or out of such a grasp gets p = 0).
    Returns (M, N, N) float64, axes object, from, to, with P[m, i, i] = 1.
    """
    feasible = np.asarray(feasible, dtype=bool)
    n_objects, n_grasps = feasible.shape
    p = np.broadcast_to(np.asarray(transition_p, dtype=np.float64), (n_objects, n_grasps, n_grasps))
    if np.any((p < 0) | (p > 1)):
        raise ValueError("transition probabilities must lie in [0, 1]")
    both_feasible = feasible[:, :, None] & feasible[:, None, :]
    success = np.where(both_feasible, p, 0.0)
    success[:, np.arange(n_grasps), np.arange(n_grasps)] = 1.0
    return success


def reach_values(success: NDArray[np.floating], steps: int) -> NDArray[np.float64]:
    """Given P, return V_steps[m, j, f].

    The best probability of holding goal f after `steps` transitions from grasp j (eqs. 12-13
    maximised over chains; holds fill shorter chains).

    success : (M, N, N) float, axes object, from, to, with P[m, i, i] = 1.
    Returns (M, N, N) float64, axes object, state, goal.
    """
    if steps < 0:
        raise ValueError("steps must be >= 0")
    n_objects, n_grasps, _ = success.shape
    values = np.broadcast_to(np.eye(n_grasps), (n_objects, n_grasps, n_grasps)).copy()
    for _ in range(steps):
        values = max_product(success, values)
    return values


def max_product(left: NDArray[np.floating], right: NDArray[np.floating]) -> NDArray[np.float64]:
    """Return out[m, i, f] = max_j left[m, i, j] * right[m, j, f] for non-negative arrays.

    One (M, N, N) multiply-and-max per j: memory stays O(M N^2) and the arrays contiguous
    (profiled 1.5x faster at M = 1000 and 5x at N = 100 than reducing an (M, N, N, N) product).
    """
    out = np.zeros(left.shape[:2] + right.shape[2:], dtype=np.float64)
    term = np.empty_like(out)
    for j in range(left.shape[2]):
        np.multiply(left[:, :, j, None], right[:, None, j, :], out=term)
        np.maximum(out, term, out=out)
    return out


def action_values(
    success: NDArray[np.floating], horizon: int = DEFAULT_HORIZON
) -> NDArray[np.float64]:
    """Q[m, i, f, j] = p_ijm * V_{D-1}[m, j, f] for j != i, 0 for j == i (II-D).

    The optimal action-state value of moving from grasp i to j with goal f, given P.

    Returns (M, N, N, N) float64, axes object, state, goal, action.
    """
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    return action_values_from(success, reach_values(success, horizon - 1))


def action_values_from(
    success: NDArray[np.floating], continuation: NDArray[np.floating]
) -> NDArray[np.float64]:
    """Given P and V_{D-1} (M, N, N) from `reach_values`, return Q as `action_values` does."""
    n_grasps = success.shape[1]
    moves = np.array(success, dtype=np.float64)
    moves[:, np.arange(n_grasps), np.arange(n_grasps)] = 0.0
    # Q[m, i, f, j] = moves[m, i, j] * V[m, j, f]
    return moves[:, :, None, :] * np.swapaxes(continuation, 1, 2)[:, None, :, :]
