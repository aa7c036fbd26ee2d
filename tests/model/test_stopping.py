"""When to stop: expected gain of the best next query and of the next batch, per object."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.model.lab import build_lab_model
from app.model.stopping import DEFAULT_STOP_THRESHOLD, stopping_advice
from app.model.strategies import expected_kl_reduction


def _model(counts=None, n_objects=2):
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    feasible = np.ones((n_objects, 4), dtype=bool)
    feasible[1, 1:] = False  # object 1: only grasp 0 is possible, nothing to ask
    return build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0,
                           counts=counts)


def _by_definition(alpha: np.ndarray) -> float:
    """Tong & Koller's expected risk reduction as defined: the expected KL from the posterior
    mean after one more observation k ~ m to the current mean m (no closed form)."""
    m = alpha / alpha.sum()
    total = 0.0
    for k in range(len(alpha)):
        after = (alpha + np.eye(len(alpha))[k]) / (alpha.sum() + 1)
        total += m[k] * float(np.sum(after * np.log(after / m)))
    return total


def test_advice_on_a_hand_solved_model() -> None:
    # Three grasps, D = 2, moves 0 -> 1, 1 -> 2 and 0 -> 2 (p = 0.8), nothing back. Only the
    # parent set (0, goal 2) has a choice: q0 = (0, 0.8 * 0.8, 0.8) / 1.44 = (0, 4/9, 5/9)
    # (eq. 16), so with h_i = 30 its Dirichlet is (40/3, 50/3); (0, goal 1) and (1, goal 2)
    # have one move each and gain nothing, and a recording of (0, 2) passes through no other
    # set that could gain. Object 1 allows grasp 0 only: nothing to ask.
    p = np.array([[0, 0.8, 0.8], [0, 0, 0.8], [0, 0, 0]])
    feasible = np.array([[True, True, True], [True, False, False]])
    model = build_lab_model(transition_p=p, feasible=feasible, horizon=2, prior_strength=30.0)
    gain = _by_definition(np.array([40 / 3, 50 / 3]))
    advice = stopping_advice(model, 0, batch=5)
    assert advice.best_query == (0, 2)
    assert_allclose(advice.best_gain, gain, rtol=1e-12)
    assert advice.batch == ((0, 2), (0, 1), (1, 2))  # the zero gains by state, then goal
    assert_allclose(advice.batch_gain, gain, rtol=1e-12)
    assert not advice.stop and advice.threshold == DEFAULT_STOP_THRESHOLD
    assert stopping_advice(model, 0, threshold=gain * 1.01).stop
    assert not stopping_advice(model, 0, threshold=gain * 0.99).stop
    nothing = stopping_advice(model, 1)
    assert nothing.best_query is None and nothing.batch == () and nothing.stop


def test_recording_enough_recommends_stopping() -> None:
    model = _model()
    counts = np.rint(2000 * model.prior.q).astype(np.int64)
    recorded = _model(counts)
    before, after = stopping_advice(model, 0), stopping_advice(recorded, 0)
    assert after.best_gain < before.best_gain / 100
    assert after.stop and not before.stop


def test_an_object_with_nothing_to_ask_says_stop() -> None:
    advice = stopping_advice(_model(), 1)
    assert advice.best_query is None and advice.batch == ()
    assert advice.best_gain == 0.0 and advice.stop
    with pytest.raises(ValueError, match="threshold"):
        stopping_advice(_model(), 0, threshold=-1.0)


def test_documented_scale_of_the_threshold() -> None:
    # stopping.py: a fresh even two-move set with h_i = 30 offers 5.2e-4 nats and falls below
    # the default threshold at h_i + N_i = 70.
    assert_allclose(expected_kl_reduction(np.array([15.0, 15.0])), 5.2e-4, rtol=0.01)
    assert expected_kl_reduction(np.array([34.5, 34.5])) > DEFAULT_STOP_THRESHOLD
    assert expected_kl_reduction(np.array([35.0, 35.0])) < DEFAULT_STOP_THRESHOLD
