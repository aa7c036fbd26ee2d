"""Progress read one object at a time equals the answer computed from the dense (M, N, N, N)
tensors: the Fig. 8 histograms and the plans learning changed (Fig. 9)."""

from __future__ import annotations

import pytest

from app.db.engine import session_scope
from app.model.active.entropy import entropies
from app.model.active.progress import changed_best_plans, entropy_histograms, ranked_by_shift
from app.services.active import progress
from app.services.lab.cache import lab_cache
from app.services.lab.state import LabSnapshot
from app.services.recording import demonstrations


@pytest.fixture
def snapshot(database_url: str) -> LabSnapshot:
    """The seed lab after the ball was shown a detour ten times (13 -> 27 -> 14, where the
    policy goes 13 -> 14 directly)."""
    cache = lab_cache(database_url)
    for _ in range(10):
        with session_scope(database_url, write=True) as session:
            demonstrations.record(session=session, cache=cache,
                                  recording=demonstrations.Recording(object_id="ball",
                                  sequence=[13, 27, 14], subject="S1"))
    return cache.current()


def test_entropy_report_equals_the_dense_histograms(snapshot: LabSnapshot) -> None:
    model = snapshot.model
    ball = snapshot.catalog.index_of_object("ball", ())
    mask = (model.prior.decided | model.learned.decided)[ball]
    expected = entropy_histograms(entropies(model.prior.q[ball][None]).normalized[0][mask],
                                  entropies(model.learned.q[ball][None]).normalized[0][mask], 7)
    report = progress.entropy_report(snapshot, object_id="ball", bins=7)
    assert (report.parent_sets, report.changed, report.increased) == (
        expected.parent_sets, expected.changed, expected.increased)
    assert report.changed > 0
    assert report.initial.counts == expected.initial.tolist()
    assert report.learned.counts == expected.learned.tolist()
    assert report.difference.counts == expected.difference.tolist()
    assert report.difference.edges == expected.difference_edges.tolist()


def test_plan_changes_equal_the_dense_ones(snapshot: LabSnapshot) -> None:
    model = snapshot.model
    ball = snapshot.catalog.index_of_object("ball", ())
    expected = ranked_by_shift(changed_best_plans(model.prior.q[ball], model.learned.q[ball],
                                                  model.success[ball], model.horizon))
    found = progress.plan_changes(snapshot, object_id="ball", limit=progress.MAX_PLAN_CHANGES)
    ids = snapshot.catalog.grasp_ids
    assert found and len(found) == len(expected)
    for change, dense in zip(found, expected, strict=True):
        assert (change.start, change.goal) == tuple(ids([dense.start, dense.goal]))
        assert change.learned.grasps == ids(dense.learned.grasps)
        assert change.learned.policy_probability == pytest.approx(
            dense.learned.policy_probability)
    assert any(c.learned.grasps == [13, 27, 14] for c in found)  # the detour now wins
    assert all(c.initial != c.learned for c in found)
