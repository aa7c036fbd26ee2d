"""Query strategies: Tong & Koller's expected KL reduction in closed form, path gains, batches."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from app.model.active import rank_parent_sets
from app.model.lab import build_lab_model
from app.model.strategies import (
    STRATEGY_NAMES,
    dirichlet_parameters,
    expected_kl_reduction,
    path_gain,
    query_gains,
    strategy,
    top_queries,
)

_ALPHAS = arrays(np.float64, st.integers(1, 6),
                 elements=st.sampled_from([0.0, 0.5, 1.0, 3.0]) | st.floats(0.01, 50.0))


def _kl(p: list[float], q: list[float]) -> float:
    return sum(a * math.log(a / b) for a, b in zip(p, q, strict=True) if a > 0)


def _entropy(p: list[float]) -> float:
    return -sum(a * math.log(a) for a in p if a > 0)


def _updated_means(alpha: list[float]) -> tuple[list[float], list[list[float]]]:
    total = sum(alpha)
    mean = [a / total for a in alpha]
    after = [[(a + (j == k)) / (total + 1) for j, a in enumerate(alpha)] for k in range(len(alpha))]
    return mean, after


def test_expected_kl_reduction_hand_solved() -> None:
    # Dir(1, 1): mean (1/2, 1/2); one more observation gives (2/3, 1/3) or (1/3, 2/3).
    expected = 2 / 3 * math.log(4 / 3) + 1 / 3 * math.log(2 / 3)
    assert_allclose(expected_kl_reduction(np.array([1.0, 1.0])), expected)
    assert_allclose(expected, 2 / 3 * math.log(2) - math.log(1.5))


@settings(max_examples=60, deadline=None)
@given(_ALPHAS)
def test_expected_kl_reduction_equals_expected_kl_of_updated_mean(alpha: np.ndarray) -> None:
    values = alpha.tolist()
    if sum(a > 0 for a in values) < 2:
        assert expected_kl_reduction(alpha) == 0.0
        return
    mean, after = _updated_means(values)
    by_kl = sum(m * _kl(a, mean) for m, a in zip(mean, after, strict=True) if m > 0)
    pairs = [(m, a) for m, a in zip(mean, after, strict=True) if m > 0]
    by_entropy = _entropy(mean) - sum(m * _entropy(a) for m, a in pairs)
    assert_allclose(expected_kl_reduction(alpha), by_kl, rtol=1e-9, atol=1e-15)
    assert_allclose(by_entropy, by_kl, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("alpha", [[1.0, 1.0], [0.5, 2.0, 4.0], [3.0, 0.2, 0.2, 1.0]])
def test_expected_kl_reduction_is_tong_koller_risk_reduction_monte_carlo(alpha) -> None:
    # Risk(alpha) - sum_k m_k Risk(alpha + e_k) = E[KL(theta || m) - KL(theta || m'_k)] with
    # theta ~ Dir(alpha) and k ~ theta: Tong & Koller's definition, without the closed form.
    rng = np.random.default_rng(7)
    a = np.array(alpha)
    theta = rng.dirichlet(a, size=400_000)
    k = (theta.cumsum(axis=1) < rng.random(len(theta))[:, None]).sum(axis=1)
    mean = a / a.sum()
    after = (a + np.eye(len(a))[k]) / (a.sum() + 1)
    # KL(theta || m) - KL(theta || m'_k) = sum_j theta_j ln(m'_kj / m_j)
    samples = np.sum(theta * np.log(after / mean), axis=1)
    error = samples.std() / math.sqrt(len(samples))
    assert abs(samples.mean() - expected_kl_reduction(a)) < 5 * error


def test_expected_kl_reduction_vanishes_like_k_minus_one_over_two_a_squared() -> None:
    for k in (2, 5, 11):
        for total in (1e3, 1e5):
            assert_allclose(expected_kl_reduction(np.full(k, total / k)),
                            (k - 1) / (2 * total**2), rtol=5e-3)


def test_expected_kl_reduction_falls_as_a_parent_set_is_recorded() -> None:
    gains = [float(expected_kl_reduction(np.array([3.0, 2.0, 1.0]) * n)) for n in (1, 2, 4, 8)]
    assert all(a > b > 0 for a, b in itertools.pairwise(gains))


def _model(p: np.ndarray, horizon: int = 3, counts: np.ndarray | None = None):
    return build_lab_model(transition_p=p, feasible=np.ones((1, p.shape[0]), dtype=bool),
                           horizon=horizon, prior_strength=30.0, counts=counts)


_P = arrays(np.float64, (4, 4), elements=st.sampled_from([0.0, 0.2, 0.8, 1.0]))


@settings(max_examples=40, deadline=None)
@given(_P, st.integers(1, 3))
def test_path_gain_equals_walk_enumeration(p: np.ndarray, horizon: int) -> None:
    model = _model(p, horizon)
    q = model.learned.q[0]
    gain = np.random.default_rng(0).random((4, 4)) * model.learned.decided[0]
    total = path_gain(q, gain, horizon)

    def walks(state: int, goal: int, moves: int) -> float:
        # Expected gain collected from `state` with `moves` moves left, by enumeration.
        if moves == 0 or state == goal:
            return 0.0
        moves_on = [j for j in range(4) if q[state, goal, j]]
        onward = sum(q[state, goal, j] * walks(j, goal, moves - 1) for j in moves_on)
        return gain[state, goal] + onward

    for state, goal in itertools.product(range(4), repeat=2):
        assert_allclose(total[state, goal], walks(state, goal, horizon), atol=1e-12)


def test_dirichlet_parameters_are_prior_pseudo_counts_plus_counts() -> None:
    p = np.full((3, 3), 0.8)
    counts = np.zeros((1, 3, 3, 3), dtype=np.int64)
    counts[0, 0, 2, 1] = 4
    model = _model(p, 2, counts)
    alpha = dirichlet_parameters(model, 0)
    assert_allclose(alpha[0, 2], 30 * model.prior.q[0, 0, 2] + counts[0, 0, 2])
    assert_allclose(alpha[0, 2] / alpha[0, 2].sum(), model.learned.q[0, 0, 2])
    assert np.all(alpha[[0, 1, 2], [0, 1, 2]] == 0)  # terminal parent sets


def test_query_gains_are_zero_outside_decided_parent_sets() -> None:
    p = np.array([[0, 0.8, 0], [0.8, 0, 0.2], [0, 0, 0]])
    model = _model(p)
    gains = query_gains(model, 0)
    assert np.all(gains[~model.learned.decided[0]] == 0)
    assert np.all(gains[model.learned.decided[0]] >= 0)
    # A single possible move teaches nothing; a choice does.
    choice = (model.learned.q[0] > 0).sum(axis=-1) >= 2
    assert choice.any() and np.all(gains[choice] > 0)


def test_top_queries_are_distinct_best_first_ties_by_state_then_goal() -> None:
    scores = np.array([[-np.inf, 2.0, 1.0], [2.0, -np.inf, 3.0], [0.5, 2.0, -np.inf]])
    assert top_queries(scores, 4) == [(1, 2), (0, 1), (1, 0), (2, 1)]
    assert len(top_queries(scores, 100)) == 6
    with pytest.raises(ValueError, match="batch size"):
        top_queries(scores, 0)


@settings(max_examples=30, deadline=None)
@given(_P, st.integers(1, 12))
def test_entropy_batch_is_the_paper_ranking(p: np.ndarray, k: int) -> None:
    model = _model(p)
    ranked = rank_parent_sets(model.learned, 0)
    chosen = strategy("batch-entropy", batch=k).select(model, 0, np.random.default_rng(0))
    assert chosen == list(zip(ranked.state[:k].tolist(), ranked.goal[:k].tolist(), strict=True))


@settings(max_examples=30, deadline=None)
@given(_P, st.sampled_from(STRATEGY_NAMES))
def test_every_strategy_picks_distinct_decided_parent_sets(p: np.ndarray, name: str) -> None:
    model = _model(p)
    chosen = strategy(name, batch=5).select(model, 0, np.random.default_rng(1))
    decided = int(model.learned.decided[0].sum())
    expected = min(decided, 5 if name.startswith("batch-") else 1)
    assert len(chosen) == len(set(chosen)) == expected
    assert all(model.learned.decided[0, s, g] for s, g in chosen)


def test_expected_kl_prefers_the_less_recorded_parent_set() -> None:
    p = np.full((3, 3), 0.8)
    counts = np.zeros((1, 3, 3, 3), dtype=np.int64)
    model = _model(p, 2, counts)
    first = strategy("expected-kl").select(model, 0, np.random.default_rng(0))[0]
    counts[0, first[0], first[1], [g for g in range(3) if g != first[0]]] = 50
    recorded = _model(p, 2, counts)
    assert strategy("expected-kl").select(recorded, 0, np.random.default_rng(0))[0] != first


def test_unknown_strategy_names_the_allowed_ones() -> None:
    with pytest.raises(ValueError, match="batch-entropy"):
        strategy("greedy")
    assert strategy("batch-random", batch=7).batch == 7
    assert strategy("random", batch=7).batch == 1
