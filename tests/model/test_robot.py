"""The robot's own experience: Beta posteriors of p_ijm and the policy regenerated from them."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.lab import build_lab_model
from app.model.planning.kbest import best_sequences
from app.model.robot import (
    Execution,
    execution_counts,
    robot_lab_model,
    robot_policy,
    success_posterior,
)
from tests.model.strategies import success_tensors

_EXECUTIONS = st.lists(
    st.builds(Execution, st.integers(0, 1), st.integers(0, 3), st.integers(0, 3), st.booleans())
    .filter(lambda e: e.start != e.end), max_size=30)


@settings(max_examples=40, deadline=None)
@given(_EXECUTIONS, st.floats(0.0, 50.0))
def test_beta_posterior_equals_counting_loop(executions, strength) -> None:
    expert = np.random.default_rng(0).choice([0.0, 0.2, 0.8], (2, 4, 4))
    successes, failures = execution_counts(executions, 2, 4)
    posterior = success_posterior(expert, successes, failures, strength)
    for m, i, j in itertools.product(range(2), range(4), range(4)):
        tried = [e.success for e in executions if (e.object_index, e.start, e.end) == (m, i, j)]
        if i == j:
            assert posterior.mean[m, i, j] == 1.0
            continue
        a = strength * expert[m, i, j] + sum(tried)
        b = strength * (1 - expert[m, i, j]) + len(tried) - sum(tried)
        assert_allclose([posterior.alpha[m, i, j], posterior.beta[m, i, j]], [a, b], atol=1e-12)
        assert_allclose(posterior.mean[m, i, j], a / (a + b) if a + b else 0.0)


def test_without_executions_the_robot_policy_is_the_initial_policy() -> None:
    p = np.random.default_rng(1).choice([0.0, 0.2, 0.8], (5, 5))
    model = build_lab_model(transition_p=p, feasible=np.ones((2, 5), dtype=bool), horizon=3,
                            prior_strength=30.0)
    none = np.zeros_like(model.success, dtype=np.int64)
    posterior = success_posterior(model.success, none, none)
    assert_allclose(posterior.mean, model.success)
    policy = robot_policy(posterior, 3)
    assert_allclose(policy.q, model.prior.q)
    assert_array_equal(policy.status, model.prior.status)


def test_learned_success_converges_to_the_robots_true_rates() -> None:
    p = np.array([[0, 0.8, 0.2, 0.0], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.0, 0.2, 0.8, 0]])
    model = build_lab_model(transition_p=p, feasible=np.ones((1, 4), dtype=bool), horizon=3,
                            prior_strength=30.0)
    # The robot's hand differs from a human's: some easy moves are hard, one impossible is not.
    true_p = model.success.copy()
    true_p[0, 0, 1], true_p[0, 1, 2], true_p[0, 0, 3], true_p[0, 2, 3] = 0.3, 0.1, 0.6, 0.95
    rng = np.random.default_rng(2)
    moves = [(i, j) for i in range(4) for j in range(4) if i != j]
    errors = []
    for trials in (10, 100, 2000):
        executions = [Execution(0, i, j, bool(rng.random() < true_p[0, i, j]))
                      for i, j in moves for _ in range(trials)]
        posterior = success_posterior(model.success, *execution_counts(executions, 1, 4))
        errors.append(np.abs(posterior.mean - true_p).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.03
    mean = posterior.mean[0, 0, 1]
    assert_allclose(posterior.variance[0, 0, 1], mean * (1 - mean) / (10 + 2000 + 1))
    # The regenerated policy plans with what the robot can do: 0 -> 1 -> 2 was the expert's best
    # chain to 2 (0.8 * 0.8) but the robot succeeds at it 3 % of the time.
    expert_plan = best_sequences(model.prior.q[0, :, 2, :], model.success[0], 0, 2, 3)[0]
    robot = robot_policy(posterior, 3)
    robot_plan = best_sequences(robot.q[0, :, 2, :], posterior.mean[0], 0, 2, 3)[0]
    assert expert_plan.grasps == (0, 1, 2)
    # ... and goes through 3, which the expert called impossible from 0 but works for the robot.
    assert robot_plan.grasps == (0, 3, 2)
    assert_allclose(robot_plan.success_probability, 0.6 * 0.8, atol=0.03)


def test_invalid_executions_are_refused() -> None:
    with pytest.raises(ValueError, match="hold"):
        execution_counts([Execution(0, 1, 1, True)], 1, 3)
    with pytest.raises(ValueError, match="below"):
        execution_counts([Execution(1, 0, 1, True)], 1, 3)
    with pytest.raises(ValueError, match="strength"):
        success_posterior(np.zeros((1, 2, 2)), np.zeros((1, 2, 2)), np.zeros((1, 2, 2)), -1.0)


@settings(max_examples=20, deadline=None)
@given(success_tensors(max_grasps=4))
def test_robot_policy_rows_are_distributions(success) -> None:
    posterior = success_posterior(success, np.zeros_like(success), np.zeros_like(success))
    policy = robot_policy(posterior, 2)
    assert_allclose(policy.q.sum(axis=-1), policy.decided.astype(float))


def test_robot_lab_model_plans_with_the_learned_p() -> None:
    p = np.random.default_rng(3).choice([0.0, 0.2, 0.8], (5, 5))
    feasible = np.ones((2, 5), dtype=bool)
    feasible[1, 4] = False
    expert = build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0)
    none = np.zeros_like(expert.success, dtype=np.int64)
    unchanged = robot_lab_model(expert, none, none)
    assert_allclose(unchanged.success, expert.success)
    assert_allclose(unchanged.prior.q, expert.prior.q)
    successes, failures = execution_counts(
        [Execution(1, 0, 4, True)] * 5 + [Execution(0, 0, 1, False)] * 20, 2, 5)
    learned = robot_lab_model(expert, successes, failures, strength=10.0)
    posterior = success_posterior(expert.success, successes, failures, 10.0)
    assert_allclose(learned.success, posterior.mean)
    assert learned.success[1, 0, 4] == pytest.approx(5 / 15)  # ruled out, yet it worked
    policy = robot_policy(posterior, 3)
    assert_allclose(learned.prior.q, policy.q)
    assert_array_equal(learned.prior.status, policy.status)
    assert_array_equal(learned.prior_strength, expert.prior_strength)
