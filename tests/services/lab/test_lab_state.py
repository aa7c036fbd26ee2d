"""The snapshot a request answers from: every stored input read and built into the model."""

from __future__ import annotations

import numpy as np
import pytest

from app.db.engine import session_scope
from app.model.robot import Execution
from app.model.taxonomy import CLASS_CODES, TransitionClass
from app.services import transitions
from app.services.lab import hyperparameters
from app.services.lab.cache import lab_cache
from app.services.lab.state import load_snapshot
from app.services.recording import demonstrations, robot


def test_the_snapshot_holds_every_stored_input(database_url: str) -> None:
    cache = lab_cache(database_url)
    writes = [
        lambda s: transitions.set_override(session=s, cache=cache, from_grasp=13, to_grasp=14,
                                           transition_class="impossible", object_id="ball"),
        lambda s: hyperparameters.set_prior_strength(session=s, cache=cache, object_id="pen",
                                                     prior_strength=5.0),
        lambda s: hyperparameters.update(session=s, p_complex=0.3),
        lambda s: demonstrations.record(session=s, cache=cache,
                                        recording=demonstrations.Recording(object_id="ball",
                                        sequence=[24, 13, 27], subject="S1")),
        lambda s: robot.record(session=s, cache=cache, object_id="ball", start=24, end=13,
                               success=True),
    ]
    for write in writes:
        with session_scope(database_url, write=True) as session:
            write(session)
    with session_scope(database_url, snapshot=True) as session:
        snapshot = load_snapshot(session)
    catalog, model = snapshot.catalog, snapshot.model
    ball, pen = (catalog.index_of_object(o, ()) for o in ("ball", "pen"))
    g13, g14, g24, g27 = (catalog.index_of_grasp(g, ()) for g in (13, 14, 24, 27))
    assert snapshot.revision == len(writes)
    assert snapshot.overridden[ball, g13, g14] and not snapshot.overridden[pen, g13, g14]
    assert snapshot.class_codes[ball, g13, g14] == CLASS_CODES[TransitionClass.IMPOSSIBLE]
    assert model.success[ball, g13, g14] == 0.0
    complex_cells = model.success[snapshot.class_codes == CLASS_CODES[TransitionClass.COMPLEX]]
    assert set(np.unique(complex_cells)) == {0.3}
    # A grasp the object rules out makes its transitions impossible
    # (transition_rules.object_classes).
    g11 = catalog.index_of_grasp(11, ())
    assert 11 in catalog.objects[pen].infeasible_grasps
    assert snapshot.class_codes[pen, g11, g24] == CLASS_CODES[TransitionClass.IMPOSSIBLE]
    assert snapshot.classes.rule_names[snapshot.classes.rule[pen, g11, g24]] == \
        "infeasible_grasp"
    assert (model.prior_strength[pen] == 5.0).all() and (model.prior_strength[ball] == 30.0).all()
    assert model.observed[(ball, g27)][g24, g13] == model.observed[(ball, g27)][g13, g27] == 1
    assert sum(int(part.sum()) for part in model.observed.values()) == 2
    assert snapshot.robot.successes[ball, g24, g13] == 1 == snapshot.robot.successes.sum()
    assert snapshot.robot.failures.sum() == 0
    # The cache, advanced in place by the last two writes, holds the same model.
    cached = cache.current()
    assert cached.revision == snapshot.revision
    np.testing.assert_array_equal(cached.model.policy_slice("learned", ball, g27).q,
                                  model.policy_slice("learned", ball, g27).q)
    np.testing.assert_array_equal(cached.robot.successes, snapshot.robot.successes)


def test_robot_experience_counts_one_more_execution_and_builds_its_model_once(
    database_url: str,
) -> None:
    snapshot = lab_cache(database_url).current()
    moves = (snapshot.model.success > 0) & ~np.eye(snapshot.model.n_grasps, dtype=bool)
    m, i, j = (int(k) for k in np.argwhere(moves)[0])  # a possible move, not a hold
    expert = snapshot.model.success[m, i, j]
    after = snapshot.robot.with_execution(Execution(object_index=m, start=i, end=j,
                                                    success=False))
    assert after.failures[m, i, j] == 1 == after.failures.sum()
    assert snapshot.robot.failures.sum() == 0  # the snapshot's own is untouched
    learned = after.model(snapshot.model, 10.0)
    assert after.model(snapshot.model, 10.0) is learned  # built once
    # Beta(10 p, 10 (1 - p)) after one failure: mean 10 p / 11 (paper V).
    assert learned.success[m, i, j] == pytest.approx(10 * expert / 11)
