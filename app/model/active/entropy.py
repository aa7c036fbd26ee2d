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

#: Elements of q per block of the entropy computation (32 MB of float64).
_BLOCK_ELEMENTS = 1 << 22


@dataclass(frozen=True, slots=True)
class Entropies:
    """Per parent set (M, N, N), axes object, state, goal: H, H' and the action count K."""

    entropy: NDArray[np.float64]
    normalized: NDArray[np.float64]
    actions: NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class OrderedParentSets:
    """Parent sets, best query first, as object, state and goal indices (K,)."""

    object_index: NDArray[np.int64]
    state: NDArray[np.int64]
    goal: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.state)

    def first(self, k: int) -> list[tuple[int, int, int]]:
        """The first k parent sets as (object, state, goal)."""
        return list(zip(self.object_index[:k].tolist(), self.state[:k].tolist(),
                        self.goal[:k].tolist(), strict=True))


@dataclass(frozen=True, slots=True)
class RankedParentSets(OrderedParentSets):
    """Decided parent sets by H' descending, with their entropies and action counts (K,)."""

    normalized_entropy: NDArray[np.float64]
    entropy: NDArray[np.float64]
    actions: NDArray[np.int64]


def entropies(q: NDArray[np.floating]) -> Entropies:
    """Given q (M, N, N, N), return H (eq. 18), H' (eq. 19) and K for every parent set.

    Works one block of leading rows at a time, so temporaries stay small at M = 1000.
    """
    q = np.asarray(q)
    if q.ndim < 2:
        return _block_entropies(q)
    parts = [_block_entropies(q[first:first + _block_rows(q)])
             for first in range(0, q.shape[0], _block_rows(q))]
    return Entropies(*(np.concatenate([getattr(p, name) for p in parts])
                       for name in ("entropy", "normalized", "actions")))


def _block_rows(q: NDArray[np.floating]) -> int:
    """Leading rows of q per block of about _BLOCK_ELEMENTS elements."""
    return max(1, _BLOCK_ELEMENTS * q.shape[0] // max(q.size, 1))


def _block_entropies(q: NDArray[np.floating]) -> Entropies:
    """H, H' and K of every parent set of one block."""
    positive = q > 0
    terms = np.log(q, where=positive, out=np.zeros(q.shape, dtype=np.float64))
    terms *= q
    entropy = -terms.sum(axis=-1)
    actions = positive.sum(axis=-1)
    log_k = np.log(np.maximum(actions, 1)).astype(np.float64)
    normalized = np.divide(entropy, log_k, out=np.zeros_like(entropy), where=actions > 1)
    # Rounding can push a uniform row a hair outside [0, 1] and a one-hot row below 0.
    return Entropies(np.maximum(entropy, 0.0), np.clip(normalized, 0.0, 1.0), actions)


def rank_parent_sets(policy: Policy, object_index: int | None = None) -> RankedParentSets:
    """The decided parent sets (optionally of one object), by H' descending; deterministic ties.

    Ties are broken by H descending, then object, state and goal ascending.
    """
    if object_index is None:
        values, decided, first = entropies(policy.q), policy.decided, 0
    else:  # only that object's entropies are needed
        block = slice(object_index, object_index + 1)
        values, decided, first = entropies(policy.q[block]), policy.decided[block], object_index
    objects, states, goals = np.nonzero(decided)
    normalized = values.normalized[objects, states, goals]
    entropy = values.entropy[objects, states, goals]
    actions = values.actions[objects, states, goals]
    objects = objects + first
    # lexsort: last key is primary.
    order = np.lexsort((goals, states, objects, -entropy, -normalized))
    return RankedParentSets(
        object_index=objects[order],
        state=states[order],
        goal=goals[order],
        normalized_entropy=normalized[order],
        entropy=entropy[order],
        actions=actions[order],
    )
