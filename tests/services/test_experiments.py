"""Simulation summaries: where stopping rules fire and what stopping there costs."""

from __future__ import annotations

import numpy as np
import pytest

from app.model.experiments.simulation import LearningCurves
from app.services.experiments import settled_rule, stopping_rule


def _curves(measure: list[float], agreement: list[float],
            changed: list[float] | None = None) -> LearningCurves:
    """One strategy, one seed, checkpoints every 50 recordings up to 300; `changed` the plans
    changed over 100 recordings (NaN for the first two checkpoints)."""
    shape = (1, 1, len(measure))
    zero = np.zeros(shape)
    values = np.array(measure).reshape(shape)
    agree = np.array(agreement).reshape(shape)
    fractions = np.array([np.nan, np.nan, *(changed or [0.0] * (len(measure) - 2))])
    return LearningCurves(0, ("s",), np.arange(0, 50 * len(measure), 50), zero, zero,
                          1.0 - agree, agree, zero, values, values[..., ::-1].copy(), agree,
                          {100: fractions.reshape(shape)})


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


def test_the_settled_rule_fires_once_few_plans_changed_over_its_window() -> None:
    agreement = [0.5, 0.6, 0.7, 0.8, 0.8, 0.9, 1.0]
    curves = _curves([0.0] * 7, agreement, changed=[0.2, 0.05, 0.0, 0.03, 0.0])
    found = settled_rule(curves, 0, window=100, most_changed=0.01)
    assert found["recordings_at_stop"] == 200 and found["recordings_saved"] == 100
    assert found["plan_agreement_cost"] == pytest.approx(0.2)
    # What stopping after 70 % of the budget (at 200 of 300) costs, whatever the rule.
    assert found["fixed_70_recordings"] == 200
    assert found["fixed_70_agreement_cost"] == pytest.approx(0.2)
    assert settled_rule(curves, 0, window=100, most_changed=0.1)["recordings_at_stop"] == 150
    never = _curves([0.0] * 7, agreement, changed=[0.2] * 5)
    assert settled_rule(never, 0, window=100)["recordings_at_stop"] == 300
