"""Plan tables and the lab model's bounded views: equal to the dense policy and to enumeration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model import baseline
from app.model.active.entropy import rank_parent_sets
from app.model.lab import LabModel, build_lab_model
from app.model.learning import observations
from app.model.mdp import action_values
from app.model.planning.kbest import best_sequences
from app.model.planning.table import PLAN_ORDERS, plan_table
from app.model.policy import initial_policy
from tests.model.plans import assert_plans_match_enumeration

_P = arrays(np.float64, (5, 5), elements=st.sampled_from([0.0, 0.2, 0.8, 1.0]))
_FEASIBLE = arrays(np.bool_, (2, 5), elements=st.booleans() | st.just(True))
_SEQUENCES = st.lists(st.tuples(st.integers(0, 1), st.lists(st.integers(0, 4), min_size=2,
                                                            max_size=5)), max_size=6)
_STRENGTH = st.sampled_from([0.0, 1.0, 30.0])


def _learned_model(p, feasible, demonstrations, strength) -> LabModel:
    model = build_lab_model(transition_p=p, feasible=feasible, horizon=3,
                            prior_strength=strength)
    for object_index, sequence in demonstrations:
        try:
            model = model.with_observations(object_index, observations(sequence, 3))
        except ValueError:
            continue
    return model


def _enumerated(weights, start, goal, horizon):
    """(probability, chain) of every chain with positive product, best first."""
    found = [(baseline.chain_product(weights, c), c)
             for c in baseline.chains(weights.shape[0], start, goal, horizon)]
    return sorted(((p, c) for p, c in found if p > 0), key=lambda e: (-e[0], len(e[1]), e[1]))


@settings(max_examples=60, deadline=None)
@given(_P, _FEASIBLE, _SEQUENCES, _STRENGTH, st.integers(1, 4), st.sampled_from(PLAN_ORDERS))
def test_plan_equals_enumeration_under_both_policies(p, feasible, demonstrations, strength, k,
                                                     order) -> None:
    model = _learned_model(p, feasible, demonstrations, strength)
    for name in ("initial", "learned"):
        dense = model.policy(name).q
        for m in range(2):
            for start in range(5):
                for goal in range(5):
                    planned = model.plan(name, m, start, goal, k, order)
                    assert_plans_match_enumeration(planned, dense[m, :, goal, :],
                                                   model.success[m], start, goal, 3, k, order)


@settings(max_examples=40, deadline=None)
@given(_P, _FEASIBLE, _SEQUENCES, _STRENGTH)
def test_slices_objects_and_ranking_equal_the_dense_policy(p, feasible, demonstrations,
                                                           strength) -> None:
    model = _learned_model(p, feasible, demonstrations, strength)
    for name in ("initial", "learned"):
        dense = model.policy(name)
        for m in range(2):
            whole = model.object_policy(name, m)
            assert_allclose(whole.q, dense.q[m])
            assert_array_equal(whole.status, dense.status[m])
            for goal in range(5):
                part = model.policy_slice(name, m, goal)
                assert_allclose(part.q, dense.q[m, :, goal, :])
                assert_array_equal(part.status, dense.status[m, :, goal])
        for object_index in (None, 0, 1):
            ranked = model.ranked_parent_sets(name, object_index)
            expected = rank_parent_sets(dense, object_index)
            for column in ("object_index", "state", "goal", "actions"):
                assert_array_equal(getattr(ranked, column), getattr(expected, column))
            assert_allclose(ranked.normalized_entropy, expected.normalized_entropy)


@settings(max_examples=30, deadline=None)
@given(_P, _FEASIBLE, _SEQUENCES)
def test_a_model_made_from_dense_tensors_plans_and_learns_like_the_built_one(
    p, feasible, demonstrations
) -> None:
    built = _learned_model(p, feasible, [], 30.0)
    given_dense = LabModel(success=built.success, horizon=3, prior=built.prior,
                           counts=built.counts, prior_strength=built.prior_strength,
                           learned=built.learned)
    for object_index, sequence in demonstrations:
        try:
            observed = observations(sequence, 3)
        except ValueError:
            continue
        built = built.with_observations(object_index, observed)
        given_dense = given_dense.with_observations(object_index, observed)
    assert_allclose(given_dense.learned.q, built.learned.q)
    assert_array_equal(given_dense.counts, built.counts)
    for m in range(2):
        for start in range(5):
            for goal in range(5):
                assert ([s.grasps for s in given_dense.plan("learned", m, start, goal, 2)]
                        == [s.grasps for s in built.plan("learned", m, start, goal, 2)])


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (3, 6, 6), elements=st.sampled_from([0.0, 0.25, 0.5, 1.0]))
       | arrays(np.float64, (3, 6, 6), elements=st.floats(0.0, 1.0, width=32)),
       st.integers(1, 4))
def test_plan_table_best_chains_are_simple_and_optimal(weights, horizon) -> None:
    goals = np.array([0, 3, 5])
    table = plan_table(weights, np.ones_like(weights), goals, horizon, "likelihood")
    for index, goal in enumerate(goals):
        for start in range(6):
            best = table.best(index, start)
            if start == goal:
                assert best is not None and best.grasps == (goal,)
                continue
            expected = _enumerated(weights[index], start, goal, horizon)
            if not expected:
                assert best is None
                continue
            assert best is not None and len(set(best.grasps)) == len(best.grasps)
            assert best.grasps[0] == start and best.grasps[-1] == goal
            assert_allclose(best.policy_probability, expected[0][0], rtol=1e-12)
            assert_allclose(best.policy_probability,
                            baseline.chain_product(weights[index], best.grasps), rtol=1e-12)
            if set(np.unique(weights[index])) <= {0.0, 0.25, 0.5, 1.0}:  # exact products
                ties = [c for q, c in expected if q == expected[0][0]]
                assert best.grasps == min(ties, key=lambda c: (len(c), c))
            # Bounds stay admissible in float32: never below the best product within r moves.
            for remaining in range(horizon):
                within = _enumerated(weights[index], start, goal, remaining)
                assert table.bounds[index, remaining, start] >= (within[0][0] if within else 0)


def test_best_sequences_refuses_a_table_slice_of_another_goal() -> None:
    weights = np.full((3, 3), 0.5)
    table = plan_table(weights[None], np.ones((1, 3, 3)), np.array([2]), 3)
    with pytest.raises(ValueError, match="not for goal 1"):
        best_sequences(weights, np.ones((3, 3)), 0, 1, 3, 2, table=table, index=0)


def test_initial_policy_in_place_equals_the_copying_one() -> None:
    success = np.random.default_rng(0).choice([0.0, 0.2, 0.8], (2, 5, 5))
    success[:, np.arange(5), np.arange(5)] = 1.0
    value = action_values(success, 3)
    copied = initial_policy(value)
    in_place = initial_policy(value.copy(), overwrite=True)
    assert_array_equal(in_place.q, copied.q)
    assert_array_equal(in_place.status, copied.status)


@settings(max_examples=30, deadline=None)
@given(_P, _FEASIBLE, _SEQUENCES, st.sampled_from(PLAN_ORDERS))
def test_kept_slice_rows_follow_every_demonstration(p, feasible, demonstrations, order) -> None:
    # Plan every slice before each demonstration, so that the rows a model keeps (and shares
    # with the models derived from it) are there to go stale if they were ever reused wrongly.
    model = build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=1.0)
    for object_index, sequence in [*demonstrations, (0, [])]:
        dense = model.policy("learned").q
        for m, start, goal in np.ndindex(2, 5, 5):
            planned = model.plan("learned", m, start, goal, 3, order)
            assert_plans_match_enumeration(planned, dense[m, :, goal, :], model.success[m],
                                           start, goal, 3, 3, order)
        if len(sequence) >= 2:
            try:
                model = model.with_observations(object_index, observations(sequence, 3))
            except ValueError:
                continue
