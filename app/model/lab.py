"""The whole model of a lab at one moment: MDP, initial and learned policy (II, III).

`build_lab_model` runs the full pipeline once (eqs. 4-17); `with_observations` applies new or
retracted demonstrations by recomputing only the parent-set rows they touched (eq. 17 is local
to a parent set), so a submission never rebuilds the policy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from app.model.learning import Observation
from app.model.mdp import action_values, success_tensor
from app.model.policy import Policy, initial_policy, posterior_policy

PolicyName = Literal["initial", "learned"]


@dataclass(frozen=True, slots=True)
class LabModel:
    """P (M, N, N), the prior q0, the counts N and the learned posterior, all index-based."""

    success: NDArray[np.float64]
    horizon: int
    prior: Policy
    counts: NDArray[np.int64]
    prior_strength: NDArray[np.float64]
    learned: Policy

    @property
    def n_objects(self) -> int:
        return int(self.success.shape[0])

    @property
    def n_grasps(self) -> int:
        return int(self.success.shape[1])

    def policy(self, name: PolicyName) -> Policy:
        """The initial (expert) or learned (posterior) policy."""
        return self.prior if name == "initial" else self.learned

    def with_observations(
        self, object_index: int, observed: Sequence[Observation], delta: int = 1
    ) -> LabModel:
        """Return the model after adding (delta=+1) or removing (delta=-1) one demonstration's
        observations; only the touched parent sets are recomputed (eq. 17)."""
        if not observed:
            return self
        counts = self.counts.copy()
        for o in observed:
            counts[object_index, o.state, o.goal, o.action] += delta
        if np.any(counts[object_index] < 0):
            raise ValueError("removing observations that were never added")
        rows = (
            np.full(len(observed), object_index),
            np.array([o.state for o in observed]),
            np.array([o.goal for o in observed]),
        )
        part = posterior_policy(
            Policy(self.prior.q[rows], self.prior.status[rows]),
            counts[rows],
            self.prior_strength[rows],
        )
        q = self.learned.q.copy()
        status = self.learned.status.copy()
        q[rows] = part.q
        status[rows] = part.status
        return replace(self, counts=counts, learned=Policy(q, status))


def build_lab_model(
    *,
    transition_p: NDArray[np.floating],
    feasible: NDArray[np.bool_],
    horizon: int,
    prior_strength: float | NDArray[np.floating],
    counts: NDArray[np.integer] | None = None,
) -> LabModel:
    """Given expert p (N, N) or (M, N, N), feasibility (M, N), D, h_i and counts, return the model."""
    success = success_tensor(transition_p, feasible)
    prior = initial_policy(action_values(success, horizon))
    if counts is None:
        counts = np.zeros(prior.q.shape, dtype=np.int64)
    strength = np.broadcast_to(
        np.asarray(prior_strength, dtype=np.float64), prior.status.shape
    ).copy()
    learned = posterior_policy(prior, counts, strength)
    return LabModel(
        success=success,
        horizon=horizon,
        prior=prior,
        counts=np.asarray(counts, dtype=np.int64),
        prior_strength=strength,
        learned=learned,
    )
