"""Active learning: rank parent sets (state, goal, object) by normalised entropy (III-B.2).

    H(g_i, g_f, o_m)  = sum_j -q_ijfm ln q_ijfm                      (eq. 18)
    H'(g_i, g_f, o_m) = H / ln K, K = number of actions with q > 0   (eq. 19)

H' is 0 where K <= 1 (a single possible move carries no uncertainty). The parent sets of highest
H' are the next demonstrations to record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.policy import Policy


@dataclass(frozen=True, slots=True)
class Entropies:
    """Per parent set (M, N, N), axes object, state, goal: H, H' and the action count K."""

    entropy: NDArray[np.float64]
    normalized: NDArray[np.float64]
    actions: NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class RankedParentSets:
    """Decided parent sets, best query first: 1-D arrays of indices and their entropies."""

    object_index: NDArray[np.int64]
    state: NDArray[np.int64]
    goal: NDArray[np.int64]
    normalized_entropy: NDArray[np.float64]
    entropy: NDArray[np.float64]
    actions: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.state)


def entropies(q: NDArray[np.floating]) -> Entropies:
    """Given q (M, N, N, N), return H (eq. 18), H' (eq. 19) and K for every parent set."""
    positive = q > 0
    terms = np.zeros_like(q, dtype=np.float64)
    np.multiply(q, np.log(q, where=positive, out=np.zeros_like(terms)), out=terms, where=positive)
    entropy = -terms.sum(axis=-1)
    actions = positive.sum(axis=-1)
    log_k = np.log(np.maximum(actions, 1)).astype(np.float64)
    normalized = np.divide(entropy, log_k, out=np.zeros_like(entropy), where=actions > 1)
    # Rounding can push a uniform row a hair outside [0, 1] and a one-hot row below 0.
    return Entropies(np.maximum(entropy, 0.0), np.clip(normalized, 0.0, 1.0), actions)


def rank_parent_sets(policy: Policy, object_index: int | None = None) -> RankedParentSets:
    """Return the decided parent sets (optionally of one object) ordered by H' descending,
    ties broken by H descending, then object, state and goal ascending (deterministic)."""
    values = entropies(policy.q)
    mask = policy.decided.copy()
    if object_index is not None:
        keep = np.zeros(mask.shape[0], dtype=bool)
        keep[object_index] = True
        mask &= keep[:, None, None]
    objects, states, goals = np.nonzero(mask)
    normalized = values.normalized[objects, states, goals]
    entropy = values.entropy[objects, states, goals]
    # lexsort: last key is primary.
    order = np.lexsort((goals, states, objects, -entropy, -normalized))
    return RankedParentSets(
        object_index=objects[order],
        state=states[order],
        goal=goals[order],
        normalized_entropy=normalized[order],
        entropy=entropy[order],
        actions=values.actions[objects, states, goals][order],
    )
