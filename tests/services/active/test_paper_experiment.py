"""The paper's experiment on the ball (IV): 20 highest-entropy parent sets, 5 subjects each.

The entropy of each parent set then changes as eq. 17 says: for a demonstrated set it follows
the posterior (30 q0 + N) / (30 + N); sets on the chains' later steps change too (paper Fig. 8).
"""

from __future__ import annotations

import math

import numpy as np

from app.db.engine import session_scope
from app.model.active.entropy import entropies
from app.model.policy import posterior_policy
from app.services import planning
from app.services.active import queries
from app.services.lab.cache import lab_cache
from app.services.recording import demonstrations


def test_replaying_the_ball_experiment_changes_entropy_as_eq17_says(database_url: str) -> None:
    cache = lab_cache(database_url)
    before = cache.current()
    top = queries.ranked(before, object_id="ball", limit=20, strategy="entropy")  # the paper's
    assert len(top) == 20
    rng = np.random.default_rng(2013)
    demonstrated = []
    for subject in range(5):
        for query in top:
            chains = planning.sample(before, start=query.start, goal=query.goal,
                                     object_id="ball", n=20, seed=int(rng.integers(1 << 30)))
            chain = next(c for c in chains if c[-1] == query.goal)
            demonstrated.append(chain)
            with session_scope(database_url, write=True) as session:
                demonstrations.record(session=session, cache=cache,
                                      recording=demonstrations.Recording(object_id="ball",
                                      sequence=chain, subject=f"S{subject + 1}"))
    after = cache.current()
    ball = [o.id for o in after.catalog.objects].index("ball")
    # Counts: one per transition of every demonstrated chain.
    assert after.model.counts[ball].sum() == sum(len(c) - 1 for c in demonstrated)
    # The learned policy is eq. 17 applied to the prior with those counts.
    expected = posterior_policy(before.model.prior, after.model.counts, 30.0)
    np.testing.assert_allclose(after.model.learned.q, expected.q)
    changes = {(e.start, e.goal): e for e in queries.entropy_changes(after, object_id="ball")}
    # Every queried set was demonstrated 5 times and its entropy moved.
    for query in top:
        change = changes[(query.start, query.goal)]
        assert change.demonstrations >= 5
        assert not math.isclose(change.initial, change.learned)
    # More than the 20 queried sets changed: intermediate transitions update theirs (Fig. 8).
    moved = [c for c in changes.values() if c.demonstrations > 0]
    assert len(moved) > 20
    # The entropy figures are exactly H' of the learned q.
    h_norm = entropies(after.model.learned.q).normalized
    grasp = {g.id: i for i, g in enumerate(after.catalog.grasps)}
    for c in moved:
        assert math.isclose(c.learned, h_norm[ball, grasp[c.start], grasp[c.goal]], abs_tol=1e-12)
