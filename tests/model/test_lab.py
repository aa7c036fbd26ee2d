"""The assembled lab model: incremental learning equals a full rebuild (eq. 17)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model.lab import build_lab_model
from app.model.learning import count_tensor, observations

_SEQUENCES = st.lists(st.integers(0, 4), min_size=2, max_size=6)


def _model(p, feasible, counts=None):
    return build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0,
                           counts=counts)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (5, 5), elements=st.sampled_from([0.0, 0.2, 0.8])),
       st.lists(st.tuples(st.integers(0, 1), _SEQUENCES), max_size=8))
def test_incremental_updates_equal_full_rebuild(p, demonstrations) -> None:
    feasible = np.ones((2, 5), dtype=bool)
    model = _model(p, feasible)
    accepted = []
    for object_index, sequence in demonstrations:
        try:
            observed = observations(sequence, horizon=3)
        except ValueError:
            continue
        model = model.with_observations(object_index, observed)
        accepted.append((object_index, observed))
    counts = count_tensor(((m, o) for m, obs in accepted for o in obs), 2, 5)
    rebuilt = _model(p, feasible, counts)
    assert_array_equal(model.counts, counts)
    assert_allclose(model.learned.q, rebuilt.learned.q)
    assert_array_equal(model.learned.status, rebuilt.learned.status)
    # Retracting everything gives the prior back.
    for object_index, observed in accepted:
        model = model.with_observations(object_index, observed, delta=-1)
    assert_allclose(model.learned.q, model.prior.q)


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (5, 5), elements=st.sampled_from([0.0, 0.2, 0.8])),
       st.lists(st.tuples(st.integers(0, 2), _SEQUENCES), min_size=1, max_size=10))
def test_a_batch_update_equals_a_full_rebuild_and_its_plans(p, demonstrations) -> None:
    """One `with_demonstrations` over several objects (a batch): the learned policy of the
    rebuild, and the plans of one demonstration at a time."""
    feasible = np.ones((3, 5), dtype=bool)
    model = one_by_one = _model(p, feasible)
    batch: dict[int, list] = {}
    for object_index, sequence in demonstrations:
        try:
            observed = observations(sequence, horizon=3)
        except ValueError:
            continue
        batch.setdefault(object_index, []).extend(observed)
        one_by_one = one_by_one.with_observations(object_index, observed)
    model = model.with_demonstrations(batch)
    counts = count_tensor(((m, o) for m, obs in batch.items() for o in obs), 3, 5)
    rebuilt = _model(p, feasible, counts)
    assert_array_equal(model.counts, counts)
    assert_allclose(model.learned.q, rebuilt.learned.q)
    assert_array_equal(model.learned.status, rebuilt.learned.status)
    assert model.learned_plans.keys() == one_by_one.learned_plans.keys()
    for key, table in model.learned_plans.items():
        assert_array_equal(table.chains, one_by_one.learned_plans[key].chains)
        assert_allclose(table.probabilities, one_by_one.learned_plans[key].probabilities)
    assert_allclose(model.with_demonstrations(batch, delta=-1).learned.q, model.prior.q)


def test_removing_what_was_never_added_is_refused() -> None:
    model = _model(np.full((3, 3), 0.8), np.ones((1, 3), dtype=bool))
    with pytest.raises(ValueError, match="never added"):
        model.with_observations(0, observations([0, 1], 3), delta=-1)


def test_derived_values_are_kept_for_the_objects_a_demonstration_did_not_touch() -> None:
    p = np.array([[0, 0.8, 0.2], [0.8, 0, 0.8], [0.2, 0.8, 0]])
    model = build_lab_model(transition_p=p, feasible=np.ones((2, 3), dtype=bool), horizon=2,
                            prior_strength=30.0)
    built: list[int] = []

    def build(m: int):
        return lambda: built.append(m) or f"value of {m}"

    assert [model.derived(m, "key", build(m)) for m in (0, 1, 0)] == [
        "value of 0", "value of 1", "value of 0"]
    after = model.with_observations(1, observations((0, 1, 2), 2))
    assert after.derived(0, "key", build(0)) == "value of 0"
    assert after.derived(1, "key", build(1)) == "value of 1"
    assert built == [0, 1, 1]  # object 1 changed: built again; object 0 kept
