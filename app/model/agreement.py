"""Where humans disagree: per parent set, how far apart the subjects' learned policies are.

Each subject s gets its own posterior q_s from its own counts (eq. 17, same prior and h_i). Per
parent set, the subjects who demonstrated it are compared by the generalised Jensen-Shannon
divergence, weighted by how often each demonstrated it (pi_s = N_s / sum_s N_s):

    JSD = H(sum_s pi_s q_s) - sum_s pi_s H(q_s)      (H as in eq. 18, nats)

0 when they agree, at most H(pi) <= ln S; a large value marks a transition that is a matter of
personal habit rather than of the object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.active.entropy import entropies
from app.model.policy import DEFAULT_PRIOR_STRENGTH, Policy, posterior_policy


@dataclass(frozen=True, slots=True)
class SubjectAgreement:
    """Per parent set (...): the JSD of the subjects' posteriors and how much they demonstrated.

    JSD in nats (0 unless `compared`), how many subjects demonstrated it and how many observations
    they made there in all.
    """

    divergence: NDArray[np.float64]
    subjects: NDArray[np.int64]
    observations: NDArray[np.int64]

    @property
    def compared(self) -> NDArray[np.bool_]:
        """(...) bool: at least two subjects demonstrated the parent set."""
        return self.subjects >= 2


def subject_agreement(
    prior: Policy,
    subject_counts: NDArray[np.integer],
    prior_strength: float | NDArray[np.floating] = DEFAULT_PRIOR_STRENGTH,
) -> SubjectAgreement:
    """The weighted JSD of the per-subject posteriors for every parent set (...).

    Given the prior q0 (..., N) and each subject's counts (S, ..., N) (leading axis: subject).
    """
    counts = np.asarray(subject_counts)
    if counts.shape[1:] != prior.q.shape:
        raise ValueError(
            f"subject counts must have shape (S, *{prior.q.shape}), got {counts.shape}"
        )
    per_subject = posterior_policy(
        Policy(np.broadcast_to(prior.q, counts.shape),
               np.broadcast_to(prior.status, counts.shape[:-1])),
        counts,
        np.broadcast_to(np.asarray(prior_strength, dtype=np.float64), prior.status.shape),
    )
    observed = counts.sum(axis=-1)  # (S, ...)
    total = observed.sum(axis=0)
    weights = np.divide(observed, total, out=np.zeros(observed.shape), where=total > 0)
    mixture = np.einsum("s...,s...j->...j", weights, per_subject.q)
    own = np.einsum("s...,s...->...", weights, entropies(per_subject.q).entropy)
    subjects = (observed > 0).sum(axis=0)
    divergence = np.where(subjects >= 2, np.maximum(entropies(mixture).entropy - own, 0.0), 0.0)
    return SubjectAgreement(divergence=divergence, subjects=subjects, observations=total)
