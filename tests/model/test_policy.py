"""Policies: q0 proportional to Q (eqs. 15-16) and the Dirichlet posterior (eq. 17)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model import baseline
from app.model.mdp import action_values, success_tensor
from app.model.policy import ParentSetStatus, Policy, initial_policy, posterior_policy
from tests.model.strategies import count_tensors, success_tensors


def _chain_model() -> np.ndarray:
    p = np.array([[0, 0.8, 0.2], [0, 0, 0.8], [0, 0, 0]])
    return success_tensor(p, np.ones((1, 3), dtype=bool))


def test_eq16_initial_policy_is_q_normalised_hand_solved() -> None:
    policy = initial_policy(action_values(_chain_model(), horizon=2))
    assert_allclose(policy.q[0, 0, 2], [0.0, 0.64 / 0.84, 0.2 / 0.84])
    assert policy.status[0, 0, 2] == ParentSetStatus.DECIDED


def test_terminal_and_unreachable_parent_sets_have_no_distribution_and_no_nan() -> None:
    policy = initial_policy(action_values(_chain_model(), horizon=2))
    assert policy.status[0, 1, 1] == ParentSetStatus.TERMINAL
    assert policy.status[0, 2, 0] == ParentSetStatus.UNREACHABLE  # nothing leaves grasp 2
    assert not np.isnan(policy.q).any()
    assert_array_equal(policy.q[0, 2, 0], 0.0)
    assert_array_equal(policy.q[0, 1, 1], 0.0)


@settings(max_examples=60, deadline=None)
@given(success_tensors(), st.integers(1, 4))
def test_eq16_initial_policy_equals_parent_set_by_parent_set_normalisation(
    success: np.ndarray, horizon: int
) -> None:
    policy = initial_policy(action_values(success, horizon))
    q, status = baseline.initial_policy(success, horizon)
    assert_allclose(policy.q, q)
    assert_array_equal(policy.status, status)
    decided = policy.decided
    assert_allclose(policy.q.sum(axis=-1)[decided], 1.0)
    assert_array_equal(policy.q.sum(axis=-1)[~decided], 0.0)


def _posterior_by_formula(q0, status, counts, strength):
    """eq. 17 one cell at a time."""
    q = np.zeros_like(q0)
    n_objects, n_grasps = q0.shape[:2]
    for m, i, f in itertools.product(range(n_objects), range(n_grasps), range(n_grasps)):
        if i == f:
            continue
        h = strength if status[m, i, f] == ParentSetStatus.DECIDED else 0.0
        observed = [counts[m, i, f, j] if j != i else 0 for j in range(n_grasps)]
        total = h + sum(observed)
        if total == 0:
            continue
        for j in range(n_grasps):
            q[m, i, f, j] = (h * q0[m, i, f, j] + observed[j]) / total
    return q


@settings(max_examples=60, deadline=None)
@given(st.data(), success_tensors(), st.sampled_from([0.0, 1.0, 30.0, 1000.0]))
def test_eq17_posterior_equals_formula(data, success: np.ndarray, strength: float) -> None:
    prior = initial_policy(action_values(success, 3))
    counts = data.draw(count_tensors(prior.q.shape))
    learned = posterior_policy(prior, counts, strength)
    assert_allclose(learned.q, _posterior_by_formula(prior.q, prior.status, counts, strength))


def test_eq17_no_counts_gives_the_prior() -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    learned = posterior_policy(prior, np.zeros_like(prior.q, dtype=np.int64), 30.0)
    assert_allclose(learned.q, prior.q)
    assert_array_equal(learned.status, prior.status)


def test_eq17_thirty_imaginary_samples_hand_solved() -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    counts = np.zeros(prior.q.shape, dtype=np.int64)
    counts[0, 0, 2, 2] = 10  # ten subjects went straight 0 -> 2
    learned = posterior_policy(prior, counts, 30.0)
    expected_direct = (30 * 0.2 / 0.84 + 10) / 40
    assert_allclose(learned.q[0, 0, 2, 2], expected_direct)
    assert_allclose(learned.q[0, 0, 2].sum(), 1.0)


def test_eq17_counts_alone_define_a_set_the_prior_called_unreachable() -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    counts = np.zeros(prior.q.shape, dtype=np.int64)
    counts[0, 2, 0, 0] = 3
    counts[0, 2, 0, 1] = 1
    learned = posterior_policy(prior, counts, 30.0)
    assert learned.status[0, 2, 0] == ParentSetStatus.DECIDED
    assert_allclose(learned.q[0, 2, 0], [0.75, 0.25, 0.0])


@settings(max_examples=30, deadline=None)
@given(st.data(), success_tensors())
def test_eq17_posterior_of_selected_rows_equals_rows_of_whole_posterior(data, success) -> None:
    prior = initial_policy(action_values(success, 3))
    counts = data.draw(count_tensors(prior.q.shape))
    whole = posterior_policy(prior, counts, 30.0)
    rows = np.nonzero(data.draw(arrays(np.bool_, prior.status.shape)))
    part = posterior_policy(Policy(prior.q[rows], prior.status[rows]), counts[rows], 30.0)
    assert_allclose(part.q, whole.q[rows])
    assert_array_equal(part.status, whole.status[rows])


def test_per_parent_set_prior_strength_broadcasts() -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    counts = np.zeros(prior.q.shape, dtype=np.int64)
    counts[0, 0, 2, 2] = 10
    strength = np.full(prior.status.shape, 30.0)
    strength[0, 0, 2] = 0.0
    learned = posterior_policy(prior, counts, strength)
    assert_allclose(learned.q[0, 0, 2], [0.0, 0.0, 1.0])


@pytest.mark.parametrize("bad", [-1.0, np.array([-1.0])])
def test_posterior_rejects_negative_prior_strength(bad) -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    with pytest.raises(ValueError, match="prior strength"):
        posterior_policy(prior, np.zeros(prior.q.shape), bad)


def test_posterior_rejects_counts_of_wrong_shape() -> None:
    prior = initial_policy(action_values(_chain_model(), 2))
    with pytest.raises(ValueError, match="shape"):
        posterior_policy(prior, np.zeros((1, 3, 3)), 30.0)
