"""The robot's own experience: success probabilities p_ijm learned from executions (paper V).

The paper's second future direction: find the state transition probabilities from the robot
trying transitions, and generate the policy from them instead of the expert's guess. Each
p_ijm (eq. 10) gets a Beta posterior whose prior mean is the expert's P[m, i, j] (class
probability, 0 for a grasp ruled out for the object, III-A.1) with `strength` imaginary trials:

    p_ijm ~ Beta(s P[m, i, j] + S_ijm, s (1 - P[m, i, j]) + F_ijm)

S and F the observed successes and failures of i -> j on object m. Holds never fail (eq. 8).
The robot policy is then eqs. 12-16 run on the posterior mean; `robot_lab_model` wraps it in a
LabModel (its initial policy), so planning, ranking and export treat it like the others.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.lab import LabModel, build_lab_model
from app.model.mdp import action_values
from app.model.policy import Policy, initial_policy

#: Imaginary trials behind the expert's guess of each p_ijm.
DEFAULT_EXECUTION_PRIOR_STRENGTH = 10.0


@dataclass(frozen=True, slots=True)
class Execution:
    """One attempt of the robot at the transition start -> end with an object."""

    object_index: int
    start: int
    end: int
    success: bool


@dataclass(frozen=True, slots=True)
class SuccessPosterior:
    """Beta(alpha, beta) per transition, (M, N, N) axes object, from, to (holds: p = 1)."""

    alpha: NDArray[np.float64]
    beta: NDArray[np.float64]

    @property
    def mean(self) -> NDArray[np.float64]:
        """(M, N, N) posterior mean of p_ijm; 0 where the prior says 0 and nothing succeeded."""
        total = self.alpha + self.beta
        return np.divide(self.alpha, total, out=np.zeros_like(total), where=total > 0)

    @property
    def variance(self) -> NDArray[np.float64]:
        """(M, N, N) posterior variance of p_ijm."""
        total = self.alpha + self.beta
        mean = self.mean
        return np.divide(mean * (1.0 - mean), total + 1.0, out=np.zeros_like(total),
                         where=total > 0)


def execution_counts(
    executions: Iterable[Execution], n_objects: int, n_grasps: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Return the successes and failures (M, N, N), axes object, from, to, of the executions.

    Raises ValueError for a hold (start == end: it cannot fail, eq. 8) or an index out of range.
    """
    rows = [(e.object_index, e.start, e.end, e.success) for e in executions]
    successes = np.zeros((n_objects, n_grasps, n_grasps), dtype=np.int64)
    failures = np.zeros_like(successes)
    if not rows:
        return successes, failures
    index = np.asarray(rows, dtype=np.int64)
    if np.any(index[:, 1] == index[:, 2]):
        raise ValueError("an execution must move between two different grasps (a hold never fails)")
    limits = np.array([n_objects, n_grasps, n_grasps])
    if np.any(index[:, :3] < 0) or np.any(index[:, :3] >= limits):
        raise ValueError(
            f"execution indices must lie below (objects, grasps) = {n_objects, n_grasps}"
        )
    succeeded = index[:, 3].astype(bool)
    np.add.at(successes, tuple(index[succeeded, :3].T), 1)
    np.add.at(failures, tuple(index[~succeeded, :3].T), 1)
    return successes, failures


def success_posterior(
    expert_success: NDArray[np.floating],
    successes: NDArray[np.integer],
    failures: NDArray[np.integer],
    strength: float = DEFAULT_EXECUTION_PRIOR_STRENGTH,
) -> SuccessPosterior:
    """The Beta posterior of every p_ijm (module docstring); holds stay certain successes.

    Given the expert P (M, N, N) from `mdp.success_tensor` and the execution counts.
    """
    if strength < 0:
        raise ValueError("execution prior strength must be >= 0")
    prior_mean = np.asarray(expert_success, dtype=np.float64)
    alpha = strength * prior_mean + successes
    beta = strength * (1.0 - prior_mean) + failures
    n_grasps = prior_mean.shape[-1]
    diagonal = np.arange(n_grasps)
    alpha[:, diagonal, diagonal] = 1.0
    beta[:, diagonal, diagonal] = 0.0
    return SuccessPosterior(alpha=alpha, beta=beta)


def robot_policy(posterior: SuccessPosterior, horizon: int) -> Policy:
    """Return the policy generated from the learned p (eqs. 12-16 on the posterior mean)."""
    return initial_policy(action_values(posterior.mean, horizon))


def robot_lab_model(
    expert: LabModel,
    successes: NDArray[np.integer],
    failures: NDArray[np.integer],
    strength: float = DEFAULT_EXECUTION_PRIOR_STRENGTH,
) -> LabModel:
    """The model whose P is the posterior mean of p_ijm from the robot's executions.

    Given the expert's model and the execution counts (M, N, N): its initial policy is
    `robot_policy`, its plans use learned p.

    Every grasp is feasible there: a grasp the expert ruled out has prior mean 0 already, and
    only a success of the robot lifts it (as for a transition the expert called impossible)."""
    posterior = success_posterior(expert.success, successes, failures, strength)
    return build_lab_model(
        transition_p=posterior.mean,
        feasible=np.ones((expert.n_objects, expert.n_grasps), dtype=bool),
        horizon=expert.horizon,
        prior_strength=expert.prior_strength,
    )
