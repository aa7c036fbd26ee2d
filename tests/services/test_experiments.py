"""Simulation summaries: where stopping rules fire and what stopping there costs."""

from __future__ import annotations

import numpy as np
import pytest

from app.model.simulation import LearningCurves
from app.services.experiments import stopping_rule


def _curves(measure: list[float], agreement: list[float]) -> LearningCurves:
    """One strategy, one seed, checkpoints every 50 recordings up to 300."""
    shape = (1, 1, len(measure))
    zero = np.zeros(shape)
    values = np.array(measure).reshape(shape)
    agree = np.array(agreement).reshape(shape)
    return LearningCurves(0, ("s",), np.arange(0, 50 * len(measure), 50), zero, zero,
                          1.0 - agree, agree, zero, values, values[..., ::-1].copy())


def test_the_rule_fires_where_the_measure_first_drops_below_the_threshold() -> None:
    curves = _curves([0.3, 0.01, 0.2, 0.01, 0.01, 0.01, 0.01], [0.5, 0.6, 0.7, 0.8, 0.8, 0.9, 1.0])
    found = stopping_rule(curves, 0, 0.05)
    assert found["recordings_at_stop"] == 50 and found["recordings_saved"] == 250
    assert found["plan_agreement_cost"] == pytest.approx(0.4)


def test_a_window_needs_the_measure_below_for_that_many_recordings() -> None:
    curves = _curves([0.3, 0.01, 0.2, 0.01, 0.01, 0.01, 0.01], [0.5, 0.6, 0.7, 0.8, 0.8, 0.9, 1.0])
    # Below from 150 on: 100 recordings later, at 250, the window has held.
    found = stopping_rule(curves, 0, 0.05, window=100)
    assert found["recordings_at_stop"] == 250
    assert found["plan_agreement_cost"] == pytest.approx(0.1)
    # Never below for 400 recordings: the budget.
    assert stopping_rule(curves, 0, 0.05, window=400)["recordings_at_stop"] == 300


def test_a_rule_may_read_another_measure() -> None:
    # `_curves` gives the lookahead measure the other one reversed: below already at 0.
    curves = _curves([0.3, 0.01, 0.2, 0.01, 0.01, 0.01, 0.01], [0.5] * 7)
    assert stopping_rule(curves, 0, 0.05, measure="best_plan_change_ahead")[
        "recordings_at_stop"] == 0
