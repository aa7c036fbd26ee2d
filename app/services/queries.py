"""Active-learning queries: parent sets ranked by normalised entropy (III-B.2, eqs. 18-19)."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel

from app.model.active import entropies
from app.services.errors import InvalidInput, NotFound
from app.services.lab_state import LabSnapshot
from app.services.planning import policy_model

MAX_LIMIT = 10000


class QueryPublic(BaseModel):
    """A parent set worth demonstrating: start (state), goal and object, in ids."""

    object: str
    start: int
    goal: int
    normalized_entropy: float
    entropy: float
    actions: int
    demonstrations: int


class ParentSetEntropyPublic(BaseModel):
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
    return snapshot.catalog.index_of_object(object_id, ("query", "object"))


def ranked(
    snapshot: LabSnapshot,
    *,
    object_id: str | None = None,
    limit: int = 20,
    policy: str = "learned",
) -> list[QueryPublic]:
    """The best `limit` queries, highest normalised entropy first (of the policy's q; the
    demonstrations are the humans' whichever the policy)."""
    if not 1 <= limit <= MAX_LIMIT:
        raise InvalidInput(f"limit must be between 1 and {MAX_LIMIT}", ("query", "limit"))
    model, which = policy_model(snapshot, policy)
    order = model.ranked_parent_sets(which, _object_filter(snapshot, object_id))
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    return [
        QueryPublic(
            object=objects[m].id,
            start=grasps[i].id,
            goal=grasps[f].id,
            normalized_entropy=float(h_norm),
            entropy=float(h),
            actions=int(k),
            demonstrations=_demonstrations(snapshot, m, i, f),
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


def next_query(
    snapshot: LabSnapshot, *, object_id: str | None = None, policy: str = "learned"
) -> QueryPublic:
    """The single best query; NotFound when no parent set has a distribution to learn."""
    found = ranked(snapshot, object_id=object_id, limit=1, policy=policy)
    if not found:
        raise NotFound("no parent set has a distribution to learn", ("query", "object"))
    return found[0]


def entropy_changes(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[ParentSetEntropyPublic]:
    """H' before and after learning for every parent set decided by either policy, by object,
    state and goal."""
    model = snapshot.model
    only = _object_filter(snapshot, object_id)
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    changes = []
    for m in range(model.n_objects) if only is None else [only]:
        initial, learned = model.object_policy("initial", m), model.object_policy("learned", m)
        before = entropies(initial.q[None]).normalized[0]
        after = entropies(learned.q[None]).normalized[0]
        changes.extend(
            ParentSetEntropyPublic(
                object=objects[m].id, start=grasps[i].id, goal=grasps[f].id,
                initial=float(before[i, f]), learned=float(after[i, f]),
                demonstrations=_demonstrations(snapshot, m, i, f))
            for i, f in zip(*np.nonzero(initial.decided | learned.decided)))
    return changes


def _demonstrations(snapshot: LabSnapshot, object_index: int, state: int, goal: int) -> int:
    """How often the humans were observed in a parent set (whichever the policy)."""
    observed = snapshot.model.observed.get((object_index, goal))
    return 0 if observed is None else int(observed[state].sum())
