"""Active-learning queries: parent sets ranked by the lab's query strategy (III-B.2).

The paper's normalised entropy (eqs. 18-19) is one of the strategies
(`app.model.active.strategies`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
from pydantic import BaseModel, Field

from app.errors import InvalidInput, NotFound
from app.model.active.entropy import entropies
from app.model.active.strategies import QUEUE_STRATEGIES, rank_queries
from app.services.lab.state import LabSnapshot
from app.services.planning import policy_model

MAX_LIMIT = 10000


class QueryPublic(BaseModel):
    """A parent set worth demonstrating.

    Start (state), goal and object, in ids, with its value under the ranking strategy and its
    entropies.
    """

    object: str
    start: int
    goal: int
    strategy: str = Field(description="the strategy that ranked it (default: query_strategy)")
    score: float = Field(description="its value under the strategy: H' (entropy), minus the "
                         "margin (margin), nats (expected-kl*), plans (expected-plan-change), "
                         "plans per recording over the next 10 (expected-plan-change-ahead)")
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


def check_strategy(strategy: str, where: tuple[str, ...] = ("query", "strategy")) -> str:
    """A queue strategy's name (InvalidInput naming the allowed ones)."""
    if strategy not in QUEUE_STRATEGIES:
        raise InvalidInput(f"strategy must be one of {', '.join(QUEUE_STRATEGIES)}", where)
    return strategy


def ranked(
    snapshot: LabSnapshot,
    *,
    object_id: str | None = None,
    limit: int = 20,
    policy: str = "learned",
    strategy: str | None = None,
    pending: Sequence[tuple[str, int, int]] = (),
) -> list[QueryPublic]:
    """The best `limit` queries by the strategy under the policy, best first.

    The strategy defaults to the lab's query_strategy; `pending` (object, start, goal) queries,
    leased to other stations, are left out and, for the strategies that can, counted as recorded (a
    joint batch, `strategies.rank_queries`). The demonstrations are the humans' whichever the
    policy.
    """
    if not 1 <= limit <= MAX_LIMIT:
        raise InvalidInput(f"limit must be between 1 and {MAX_LIMIT}", ("query", "limit"))
    name = check_strategy(strategy or snapshot.hyperparameters.query_strategy)
    model, which = policy_model(snapshot, policy)
    only = _object_filter(snapshot, object_id)
    order = rank_queries(model, name, np.random.default_rng(0),
                         objects=None if only is None else [only],
                         pending=_pending_indices(snapshot, pending), policy=which)
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    chosen = order.first(limit)
    values = {m: entropies(model.object_policy(which, m).q) for m in {m for m, _, _ in chosen}}
    return [
        QueryPublic(
            object=objects[m].id, start=grasps[i].id, goal=grasps[f].id, strategy=name,
            score=float(score), normalized_entropy=float(values[m].normalized[i, f]),
            entropy=float(values[m].entropy[i, f]), actions=int(values[m].actions[i, f]),
            demonstrations=_demonstrations(snapshot, m, i, f))
        for (m, i, f), score in zip(chosen, order.score[:limit], strict=True)
    ]


def _pending_indices(
    snapshot: LabSnapshot, pending: Sequence[tuple[str, int, int]]
) -> dict[int, list[tuple[int, int]]]:
    """Pending (object id, start id, goal id) queries as indices per object; unknown ones skipped.

    Unknown ones are, e.g., of an object since removed.
    """
    catalog, by_object = snapshot.catalog, defaultdict(list)
    objects = {o.id: m for m, o in enumerate(catalog.objects)}
    grasps = {g.id: i for i, g in enumerate(catalog.grasps)}
    for object_id, start, goal in pending:
        if object_id in objects and start in grasps and goal in grasps:
            by_object[objects[object_id]].append((grasps[start], grasps[goal]))
    return dict(by_object)


def next_query(
    snapshot: LabSnapshot, *, object_id: str | None = None, policy: str = "learned",
    strategy: str | None = None,
) -> QueryPublic:
    """The single best query; NotFound when no parent set has a distribution to learn."""
    found = ranked(snapshot, object_id=object_id, limit=1, policy=policy, strategy=strategy)
    if not found:
        raise NotFound("no parent set has a distribution to learn", ("query", "object"))
    return found[0]


def entropy_changes(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[ParentSetEntropyPublic]:
    """H' before and after learning of every parent set either policy decides.

    By object, state and goal.
    """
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
