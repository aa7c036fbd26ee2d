"""Stochastic grasp-transition policies q_ijfm = P(A_t = a_ij | S_t = g_i, T = g_f, O = o_m).

The initial policy is proportional to the optimal Q (eqs. 15-16, III-A.2); the learned policy is
its Dirichlet posterior given observed human transitions (eq. 17, III-B.1).

A policy is a (M, N, N, N) float array, axes object, state, goal, action, plus a (M, N, N)
status array, axes object, state, goal (or any selection of those rows), saying what each
parent set (S_t, T, O) is:
DECIDED (a distribution over moves j != i), TERMINAL (state == goal: hold) or UNREACHABLE
(no move has any value: no distribution, never NaN). Rows that are not DECIDED are all zero.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Imaginary samples h_i behind the expert prior (paper IV uses 30).
DEFAULT_PRIOR_STRENGTH = 30.0


class ParentSetStatus(enum.IntEnum):
    """What a parent set (state, goal, object) of the policy is."""

    DECIDED = 0
    TERMINAL = 1
    UNREACHABLE = 2


@dataclass(frozen=True, slots=True)
class Policy:
    """A stochastic policy: q (M, N, N, N) axes object, state, goal, action; status (M, N, N).

    Any selection of parent-set rows, q (..., N) with status (...), is a Policy too."""

    q: NDArray[np.float64]
    status: NDArray[np.int8]

    @property
    def decided(self) -> NDArray[np.bool_]:
        """(M, N, N) bool: parent sets with a distribution over moves."""
        return self.status == ParentSetStatus.DECIDED


def _terminal_mask(shape: tuple[int, ...]) -> NDArray[np.bool_]:
    """(M, N, N) bool, True where state == goal."""
    n_objects, n_grasps = shape[0], shape[1]
    return np.broadcast_to(np.eye(n_grasps, dtype=bool), (n_objects, n_grasps, n_grasps))


def normalize_rows(
    weights: NDArray[np.floating], terminal: NDArray[np.bool_], *, in_place: bool = False
) -> Policy:
    """The policy normalising each non-terminal parent set's action weights (eq. 16).

    Given non-negative action weights (..., N) and which parent sets (...) are terminal.

    in_place=True reuses `weights` (float64) for q: one tensor less at the peak.
    """
    totals = weights.sum(axis=-1)
    decided = (totals > 0) & ~terminal
    q = weights if in_place else np.empty_like(weights, dtype=np.float64)
    np.divide(weights, np.where(decided, totals, 1.0)[..., None], out=q)
    q[~decided] = 0.0
    status = np.full(totals.shape, ParentSetStatus.UNREACHABLE, dtype=np.int8)
    status[decided] = ParentSetStatus.DECIDED
    status[terminal] = ParentSetStatus.TERMINAL
    return Policy(q=q, status=status)


def initial_policy(action_value: NDArray[np.floating], *, overwrite: bool = False) -> Policy:
    """Given Q (M, N, N, N) from `mdp.action_values`, return q0 = Q / sum_j Q (eqs. 15-16).

    overwrite=True turns a float64 Q the caller no longer needs into q0 in place: no copy
    (profiled: the copy was the largest single cost of a whole-lab build).
    """
    weights = np.asarray(action_value, dtype=np.float64) if overwrite else np.array(
        action_value, dtype=np.float64)
    return normalize_rows(weights, _terminal_mask(weights.shape), in_place=True)


def posterior_policy(
    prior: Policy,
    counts: NDArray[np.integer] | NDArray[np.floating],
    prior_strength: float | NDArray[np.floating] = DEFAULT_PRIOR_STRENGTH,
) -> Policy:
    """Return q = (h_i q0 + N_ij) / (h_i + N_i), the Dirichlet posterior mean (eq. 17).

    Works on whole tensors (M, N, N, N) or on any selection of parent-set rows (..., N), so a
    demonstration recomputes only the parent sets it touched.
    counts : observed N_ij(S_t, T, O) in the shape of prior.q (from `learning.count_tensor`,
        which never records a hold).
    prior_strength : h_i, a scalar or anything broadcasting to prior.status (per object or per
        parent set). Where the prior has no distribution h_i counts as 0, so observed counts
        alone define the posterior there. Terminal parent sets stay terminal.
    """
    strength = np.broadcast_to(np.asarray(prior_strength, dtype=np.float64), prior.status.shape)
    if np.any(strength < 0):
        raise ValueError("prior strength must be >= 0")
    observed = np.asarray(counts, dtype=np.float64)
    if observed.shape != prior.q.shape:
        raise ValueError(f"counts must have shape {prior.q.shape}, got {observed.shape}")
    if np.any(observed < 0):
        raise ValueError("counts must be >= 0")
    strength = np.where(prior.decided, strength, 0.0)
    terminal = prior.status == ParentSetStatus.TERMINAL
    weights = strength[..., None] * prior.q
    weights += observed
    return normalize_rows(weights, terminal, in_place=True)
