"""The MDP (eqs. 4-13): success tensor, values and action values against chain enumeration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model import baseline
from app.model.mdp import action_values, reach_values, success_tensor
from tests.model.strategies import success_tensors


def test_eq8_eq9_holding_a_grasp_never_fails() -> None:
    p = np.zeros((3, 3))
    success = success_tensor(p, np.array([[True, False, True]]))
    assert_allclose(np.diagonal(success[0]), 1.0)


def test_eq10_feasible_transition_has_expert_probability() -> None:
    p = np.array([[0, 0.8, 0.2], [0.2, 0, 0], [0.8, 0.8, 0]])
    success = success_tensor(p, np.ones((1, 3), dtype=bool))
    assert success[0, 0, 1] == 0.8
    assert success[0, 2, 0] == 0.8
    assert success[0, 1, 2] == 0.0


def test_iii_a1_grasp_impossible_for_object_blocks_its_transitions() -> None:
    p = np.full((3, 3), 0.8)
    success = success_tensor(p, np.array([[True, True, True], [True, False, True]]))
    assert success[0, 0, 1] == 0.8
    assert success[1, 0, 1] == 0.0 and success[1, 1, 2] == 0.0
    assert success[1, 0, 2] == 0.8


def test_success_tensor_rejects_probabilities_outside_unit_interval() -> None:
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        success_tensor(np.full((2, 2), 1.5), np.ones((1, 2), dtype=bool))


def test_eq13_value_is_product_along_best_chain_hand_solved() -> None:
    # 0 -> 1 -> 2 is 0.8 * 0.8 = 0.64; the direct 0 -> 2 is 0.2.
    p = np.array([[0, 0.8, 0.2], [0, 0, 0.8], [0, 0, 0]])
    success = success_tensor(p, np.ones((1, 3), dtype=bool))
    assert_allclose(reach_values(success, 1)[0, 0, 2], 0.2)
    assert_allclose(reach_values(success, 2)[0, 0, 2], 0.64)
    # Holds fill shorter chains: with more steps the value stays.
    assert_allclose(reach_values(success, 4)[0, 0, 2], 0.64)
    assert_allclose(reach_values(success, 0)[0], np.eye(3))


def test_q_is_p_times_continuation_value_hand_solved() -> None:
    p = np.array([[0, 0.8, 0.2], [0, 0, 0.8], [0, 0, 0]])
    success = success_tensor(p, np.ones((1, 3), dtype=bool))
    q = action_values(success, horizon=2)
    assert_allclose(q[0, 0, 2], [0.0, 0.8 * 0.8, 0.2])
    # With D = 1 only the direct move reaches the goal.
    assert_allclose(action_values(success, horizon=1)[0, 0, 2], [0.0, 0.0, 0.2])


@settings(max_examples=60, deadline=None)
@given(success_tensors(), st.integers(1, 4))
def test_eq13_action_values_equal_chain_enumeration(success: np.ndarray, horizon: int) -> None:
    assert_allclose(action_values(success, horizon), baseline.action_values(success, horizon))


def test_horizon_must_be_positive() -> None:
    with pytest.raises(ValueError):
        action_values(np.ones((1, 2, 2)), horizon=0)
