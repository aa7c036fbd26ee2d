"""Agreement between subjects: weighted Jensen-Shannon divergence of per-subject posteriors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model.agreement import subject_agreement
from app.model.lab import build_lab_model
from tests.model.strategies import count_tensors


def _prior(n_grasps: int = 4, p: np.ndarray | None = None):
    if p is None:
        p = np.random.default_rng(0).choice([0.0, 0.2, 0.8], (n_grasps, n_grasps))
    return build_lab_model(transition_p=p, feasible=np.ones((1, n_grasps), dtype=bool), horizon=3,
                           prior_strength=30.0).prior


def _entropy(row) -> float:
    return -sum(x * math.log(x) for x in row if x > 0)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 4).flatmap(lambda s: count_tensors((s, 4, 4, 4))), st.floats(0.0, 40.0))
def test_divergence_equals_parent_set_loop(counts, strength) -> None:
    # count_tensors draws a leading axis of size S; reinterpret it as subjects of one object.
    subject_counts = counts[:, None]
    prior = _prior()
    result = subject_agreement(prior, subject_counts, strength)
    for i, f in itertools.product(range(4), range(4)):
        h = strength if prior.decided[0, i, f] else 0.0
        rows, weights = [], []
        for s in range(counts.shape[0]):
            n = counts[s, i, f]
            if n.sum() == 0:
                continue
            alpha = h * prior.q[0, i, f] + n
            rows.append(alpha / alpha.sum())
            weights.append(n.sum())
        if i == f:
            rows, weights = [], []
        total = sum(weights)
        expected = 0.0
        if len(rows) >= 2:
            mixture = sum(w / total * r for w, r in zip(weights, rows, strict=True))
            own = sum(w / total * _entropy(r) for w, r in zip(weights, rows, strict=True))
            expected = _entropy(mixture) - own
        assert result.subjects[0, i, f] == len(rows) or i == f
        assert_allclose(result.divergence[0, i, f], expected, atol=1e-12)


def test_subjects_who_agree_have_zero_divergence_and_habits_show() -> None:
    prior = _prior(p=np.full((4, 4), 0.8))
    counts = np.zeros((3, 1, 4, 4, 4), dtype=np.int64)
    counts[:, 0, 0, 3, 1] = 5  # everyone: 0 -> 1 towards 3
    counts[0, 0, 1, 3, 2] = 20  # towards 3 from 1: subject 0 always goes to 2 ...
    counts[1, 0, 1, 3, 3] = 20  # ... subject 1 always straight to 3
    result = subject_agreement(prior, counts, 30.0)
    assert result.compared[0, 0, 3] and result.subjects[0, 0, 3] == 3
    assert_allclose(result.divergence[0, 0, 3], 0.0, atol=1e-12)
    assert result.compared[0, 1, 3] and result.divergence[0, 1, 3] > 0.05
    assert result.divergence[0, 1, 3] <= math.log(2)
    assert not result.compared[0, 2, 3] and result.divergence[0, 2, 3] == 0.0
    # Stronger priors pull the subjects together.
    assert subject_agreement(prior, counts, 300.0).divergence[0, 1, 3] < result.divergence[0, 1, 3]
    swapped = subject_agreement(prior, counts[::-1], 30.0)
    assert_allclose(swapped.divergence, result.divergence)


def test_counts_must_have_a_subject_axis() -> None:
    with pytest.raises(ValueError, match="subject counts"):
        subject_agreement(_prior(), np.zeros((1, 4, 4, 4)))
