"""Active-learning queries: parent sets ranked by normalised entropy (III-B.2, eqs. 18-19)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.model.active import entropies, rank_parent_sets
from app.services.errors import InvalidInput
from app.services.lab_state import LabSnapshot
from app.services.planning import policy_model

MAX_LIMIT = 10000


@dataclass(frozen=True, slots=True)
class Query:
    """A parent set worth demonstrating: start (state), goal and object, in ids."""

    object: str
    start: int
    goal: int
    normalized_entropy: float
    entropy: float
    actions: int
    demonstrations: int


@dataclass(frozen=True, slots=True)
class ParentSetEntropy:
    """H' of one parent set under the initial and the learned policy (paper Fig. 8)."""

    object: str
    start: int
    goal: int
    initial: float
    learned: float
    demonstrations: int


def _object_filter(snapshot: LabSnapshot, object_id: str | None) -> int | None:
    if object_id is None:
        return None
    return snapshot.catalog.object_index(object_id, ("query", "object"))


def ranked(
    snapshot: LabSnapshot,
    *,
    object_id: str | None = None,
    limit: int = 20,
    policy: str = "learned",
) -> list[Query]:
    """The best `limit` queries, highest normalised entropy first (of the policy's q; the
    demonstrations are the humans' whichever the policy)."""
    if not 1 <= limit <= MAX_LIMIT:
        raise InvalidInput(f"limit must be between 1 and {MAX_LIMIT}", ("query", "limit"))
    model, which = policy_model(snapshot, policy)
    order = rank_parent_sets(model.policy(which), _object_filter(snapshot, object_id))
    observed = snapshot.model.counts.sum(axis=-1)
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    return [
        Query(
            object=objects[m].id,
            start=grasps[i].id,
            goal=grasps[f].id,
            normalized_entropy=float(h_norm),
            entropy=float(h),
            actions=int(k),
            demonstrations=int(observed[m, i, f]),
        )
        for m, i, f, h_norm, h, k in zip(
            order.object_index[:limit],
            order.state[:limit],
            order.goal[:limit],
            order.normalized_entropy[:limit],
            order.entropy[:limit],
            order.actions[:limit],
        )
    ]


def entropy_changes(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[ParentSetEntropy]:
    """H' before and after learning for every parent set decided by either policy."""
    model = snapshot.model
    initial = entropies(model.prior.q).normalized
    learned = entropies(model.learned.q).normalized
    mask = model.prior.decided | model.learned.decided
    m_filter = _object_filter(snapshot, object_id)
    if m_filter is not None:
        keep = np.zeros(mask.shape[0], dtype=bool)
        keep[m_filter] = True
        mask &= keep[:, None, None]
    observed = model.counts.sum(axis=-1)
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    return [
        ParentSetEntropy(
            object=objects[m].id,
            start=grasps[i].id,
            goal=grasps[f].id,
            initial=float(initial[m, i, f]),
            learned=float(learned[m, i, f]),
            demonstrations=int(observed[m, i, f]),
        )
        for m, i, f in zip(*np.nonzero(mask))
    ]
