"""Ranked queries and entropy changes, read one object at a time, equal the whole-lab answer
computed from the dense (M, N, N, N) tensors (the slow, obviously right way)."""

from __future__ import annotations

import numpy as np
import pytest

from app.db.engine import session_scope
from app.model.active.entropy import entropies, rank_parent_sets
from app.services.active import queries
from app.services.lab.cache import lab_cache
from app.services.lab.state import LabSnapshot
from app.services.recording import demonstrations

DEMONSTRATIONS = [("ball", [24, 14, 27]), ("ball", [24, 13, 27]), ("ball", [24, 27]),
                  ("pen", [22, 24, 29]), ("pen", [22, 29])]


@pytest.fixture
def snapshot(database_url: str) -> LabSnapshot:
    """The seed lab after a few demonstrations on two objects."""
    cache = lab_cache(database_url)
    for object_id, sequence in DEMONSTRATIONS:
        with session_scope(database_url, write=True) as session:
            demonstrations.record(session=session, cache=cache,
                                  recording=demonstrations.Recording(object_id=object_id,
                                  sequence=sequence, subject="S1"))
    return cache.current()


def _dense_ranking(snapshot: LabSnapshot, policy: str) -> list[tuple]:
    model = snapshot.model
    order = rank_parent_sets(model.policy(policy))
    observed = model.counts.sum(axis=-1)
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    return [(objects[m].id, grasps[i].id, grasps[f].id, h_norm, h, k, observed[m, i, f])
            for m, i, f, h_norm, h, k in zip(order.object_index, order.state, order.goal,
                                               order.normalized_entropy, order.entropy,
                                               order.actions)]


@pytest.mark.parametrize("policy", ["initial", "learned"])
def test_ranking_equals_the_dense_ranking(snapshot: LabSnapshot, policy: str) -> None:
    found = queries.ranked(snapshot, limit=queries.MAX_LIMIT, policy=policy, strategy="entropy")
    expected = _dense_ranking(snapshot, policy)[:queries.MAX_LIMIT]
    assert [(q.object, q.start, q.goal, q.actions, q.demonstrations) for q in found] == [
        (o, s, g, k, n) for o, s, g, _, _, k, n in expected]
    np.testing.assert_allclose([q.normalized_entropy for q in found], [e[3] for e in expected])
    np.testing.assert_allclose([q.entropy for q in found], [e[4] for e in expected])
    assert sum(q.demonstrations for q in found) > 0  # the demonstrations are counted


def test_ranking_of_one_object_is_its_part_of_the_whole(snapshot: LabSnapshot) -> None:
    every = queries.ranked(snapshot, limit=queries.MAX_LIMIT, strategy="entropy")
    pen = queries.ranked(snapshot, object_id="pen", limit=queries.MAX_LIMIT, strategy="entropy")
    assert pen == [q for q in every if q.object == "pen"]


def test_entropy_changes_equal_the_dense_ones(snapshot: LabSnapshot) -> None:
    model = snapshot.model
    before = entropies(model.prior.q).normalized
    after = entropies(model.learned.q).normalized
    observed = model.counts.sum(axis=-1)
    mask = model.prior.decided | model.learned.decided
    grasps, objects = snapshot.catalog.grasps, snapshot.catalog.objects
    expected = [(objects[m].id, grasps[i].id, grasps[f].id, before[m, i, f], after[m, i, f],
                 observed[m, i, f]) for m, i, f in zip(*np.nonzero(mask))]
    found = queries.entropy_changes(snapshot)
    assert [(c.object, c.start, c.goal, c.initial, c.learned, c.demonstrations)
            for c in found] == expected
    changed = [c for c in found if c.initial != c.learned]
    assert {c.object for c in changed} == {"ball", "pen"}
    assert queries.entropy_changes(snapshot, object_id="pen") == [
        c for c in found if c.object == "pen"]
