"""When to stop: expected gain of the best next query and of the next batch, per object."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.model.lab import build_lab_model
from app.model.stopping import DEFAULT_STOP_THRESHOLD, stopping_advice
from app.model.strategies import expected_kl_reduction, query_gains, top_queries


def _model(counts=None, n_objects=2):
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    feasible = np.ones((n_objects, 4), dtype=bool)
    feasible[1, 1:] = False  # object 1: only grasp 0 is possible, nothing to ask
    return build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0,
                           counts=counts)


def test_advice_reports_the_best_query_and_the_batch_sum() -> None:
    model = _model()
    advice = stopping_advice(model, 0, batch=5)
    gains = query_gains(model, 0)
    scores = np.where(model.learned.decided[0], gains, -np.inf)
    assert advice.best_query == top_queries(scores, 1)[0]
    assert_allclose(advice.best_gain, gains[model.learned.decided[0]].max())
    assert advice.batch == tuple(top_queries(scores, 5))
    assert_allclose(advice.batch_gain, sum(gains[s, g] for s, g in advice.batch))
    assert advice.batch_gain > advice.best_gain > DEFAULT_STOP_THRESHOLD
    assert not advice.stop
    assert stopping_advice(model, 0, threshold=advice.best_gain * 1.01).stop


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
