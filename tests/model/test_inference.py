"""Success probabilities inferred from demonstrations, against slow enumerations of chains and
walks on small random models."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.inference import (
    DemonstrationData,
    SuccessPrior,
    best_chains,
    chain_sums,
    choice_weights,
    free_cells,
    infer_success,
    inferred_lab_model,
    log_posterior,
    start_counts,
)
from app.model.lab import build_lab_model
from app.model.learning import count_tensor, observations
from app.model.mdp import reach_values, success_tensor


def _chains(n: int, start: int, goal: int, most: int) -> list[tuple[int, ...]]:
    """Every chain of at most `most` moves start -> goal without holds (revisits allowed)."""
    found = []
    for length in range(1, most + 1):
        for middle in itertools.product(range(n), repeat=length - 1):
            chain = (start, *middle, goal)
            if all(a != b for a, b in itertools.pairwise(chain)):
                found.append(chain)
    return found


def _product(p: np.ndarray, chain: tuple[int, ...]) -> float:
    return math.prod(p[a, b] for a, b in itertools.pairwise(chain))


def _reference_value(p: np.ndarray, start: int, goal: int, most: int) -> float:
    """V_most(start, goal): the best product of p over chains of at most `most` moves."""
    if start == goal:
        return 1.0
    return max((_product(p, c) for c in _chains(len(p), start, goal, most)), default=0.0)


def _reference_q(p: np.ndarray, horizon: int) -> np.ndarray:
    """q(j | i, f) (N, N, N), axes state, goal, action, from its definition (eq. 16)."""
    n = len(p)
    q = np.zeros((n, n, n))
    for i, f in itertools.product(range(n), repeat=2):
        if i == f:
            continue
        weights = [p[i, j] * _reference_value(p, j, f, horizon - 1) if j != i else 0.0
                   for j in range(n)]
        if sum(weights) > 0:
            q[i, f] = np.array(weights) / sum(weights)
    return q


def _reference_reach(q: np.ndarray, start: int, goal: int, horizon: int) -> float:
    """The probability that a walk of q from start first reaches goal within `horizon` moves,
    summed over every walk."""
    total = 0.0
    for walk in _chains(len(q), start, goal, horizon):
        if goal in walk[:-1]:
            continue
        total += math.prod(q[a, goal, b] for a, b in itertools.pairwise(walk))
    return total


def _log_beta_theta(p: float, mean: float, strength: float) -> float:
    """ln of Beta(s m, s (1 - m))'s density carried to theta = logit p."""
    a, b = strength * mean, strength * (1 - mean)
    return (a * math.log(p) + b * math.log(1 - p)
            - (math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b)))


def _reference_log_prior(p: float, expert: float, prior: SuccessPrior) -> float:
    if expert == 0:
        return math.log(p * (1 - p))  # Beta(1, 1)
    strong = math.exp(_log_beta_theta(p, expert, prior.strength))
    weak = math.exp(_log_beta_theta(p, expert, 2.0))
    return math.log((1 - prior.doubt) * strong + prior.doubt * weak)


def _reference_log_posterior(
    p: np.ndarray, free: np.ndarray, expert: np.ndarray, demonstrations: list[tuple[int, ...]],
    horizon: int, prior: SuccessPrior,
) -> float:
    """The log posterior of one object from whole demonstrations (not counts)."""
    q = _reference_q(p, horizon)
    total = 0.0
    for walk in demonstrations:
        goal = walk[-1]
        total += sum(math.log(q[a, goal, b]) for a, b in itertools.pairwise(walk))
        total -= math.log(_reference_reach(q, walk[0], goal, horizon))
    for i, j in zip(*np.nonzero(free), strict=True):
        total += _reference_log_prior(p[i, j], expert[i, j], prior)
    return total


@st.composite
def _small_cases(draw: st.DrawFn):
    """A one-object expert P, a p of its free cells in (0.05, 0.95), demonstrations, D."""
    n = draw(st.integers(3, 4))
    horizon = draw(st.integers(2, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    expert = success_tensor(rng.choice([0.0, 0.2, 0.8], (n, n), p=[0.3, 0.35, 0.35]),
                            np.ones((1, n), dtype=bool))
    off = ~np.eye(n, dtype=bool)
    moves = np.argwhere(off)
    demonstrations = []
    for _ in range(draw(st.integers(1, 6))):
        # A random walk on any moves, kept when it reaches its goal within D.
        start, goal = rng.choice(n, 2, replace=False)
        walk = [int(start)]
        while walk[-1] != goal and len(walk) <= horizon:
            walk.append(int(rng.choice([j for j in range(n) if j != walk[-1]])))
        if walk[-1] == goal:
            demonstrations.append(tuple(walk))
    counts = count_tensor([(0, o) for walk in demonstrations for o in observations(walk, horizon)],
                          1, n)
    free = free_cells(np.where(off, expert, 0.0), counts)
    p = np.where(free, rng.uniform(0.05, 0.95, (1, n, n)), 0.0)
    p[0, np.arange(n), np.arange(n)] = 1.0
    prior = SuccessPrior(strength=draw(st.sampled_from([1.0, 10.0, 30.0])),
                         doubt=draw(st.sampled_from([0.0, 0.2])))
    assert len(moves) == n * (n - 1)
    return expert, p, free, counts, demonstrations, horizon, prior


@settings(max_examples=30, deadline=None)
@given(_small_cases())
def test_log_posterior_equals_the_enumeration_of_chains_and_walks(case) -> None:
    expert, p, free, counts, demonstrations, horizon, prior = case
    classes = np.where(np.eye(p.shape[1], dtype=bool), 0.0, expert)
    value, _ = log_posterior(p, free, classes, DemonstrationData.of(counts), horizon, prior)
    expected = _reference_log_posterior(p[0], free[0], expert[0], demonstrations, horizon, prior)
    assert_allclose(value, expected, rtol=1e-9, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(_small_cases())
def test_gradient_equals_central_differences_of_the_enumeration(case) -> None:
    expert, p, free, counts, demonstrations, horizon, prior = case
    n = p.shape[1]
    classes = np.where(np.eye(n, dtype=bool), 0.0, expert)
    _, gradient = log_posterior(p, free, classes, DemonstrationData.of(counts), horizon, prior)
    step = 1e-6
    for i, j in zip(*np.nonzero(free[0]), strict=True):
        theta = math.log(p[0, i, j] / (1 - p[0, i, j]))
        sides = []
        for sign in (1, -1):
            moved = p[0].copy()
            moved[i, j] = 1 / (1 + math.exp(-(theta + sign * step)))
            sides.append(_reference_log_posterior(moved, free[0], expert[0], demonstrations,
                                                  horizon, prior))
        assert_allclose(gradient[0, i, j], (sides[0] - sides[1]) / (2 * step), rtol=1e-4,
                        atol=1e-5)
    assert np.all(gradient[~free] == 0)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 5), st.integers(1, 4), st.integers(0, 2**32 - 1))
def test_best_chains_and_their_sums_equal_enumeration(n, steps, seed) -> None:
    rng = np.random.default_rng(seed)
    p = success_tensor(rng.uniform(0, 1, (n, n)) * (rng.random((n, n)) < 0.7),
                       np.ones((1, n), dtype=bool))
    chains = best_chains(p, steps)
    assert_allclose(chains.value, reach_values(p, steps))
    weight = rng.uniform(-1, 1, (1, n, n))
    expected = np.zeros((n, n))
    for j, f in itertools.product(range(n), repeat=2):
        if j == f or chains.value[0, j, f] == 0:
            continue
        best = max(_chains(n, j, f, steps), key=lambda c: _product(p[0], c))
        # The argmax chain may differ from the enumeration's first best only at exact ties,
        # which continuous random p do not have.
        assert_allclose(_product(p[0], best), chains.value[0, j, f])
        here = j
        for r in range(steps, 0, -1):
            there = chains.moves[r - 1, 0, here, f]
            if there != here:
                expected[here, there] += weight[0, j, f]
            here = there
        assert here == f
    assert_allclose(chain_sums(chains, weight)[0], expected)


def test_start_counts_are_the_demonstrations_starts() -> None:
    walks = [(0, 1, 2), (0, 2), (1, 0, 1, 2), (3, 1), (3, 2, 3, 1)]
    counts = count_tensor([(0, o) for w in walks for o in observations(w, 4)], 1, 4)
    starts = start_counts(counts)
    expected = np.zeros((1, 4, 4), dtype=np.int64)
    for walk in walks:
        expected[0, walk[0], walk[-1]] += 1
    assert_array_equal(starts, expected)


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 6), st.integers(2, 5), st.integers(0, 2**32 - 1))
def test_choices_do_not_fix_a_potential_over_the_grasps(n, horizon, seed) -> None:
    """p_ij e^(phi_i - phi_j) gives every parent set the same q: the direction the data leave
    to the prior (module docstring)."""
    rng = np.random.default_rng(seed)
    p = success_tensor(rng.uniform(0.05, 0.5, (n, n)), np.ones((1, n), dtype=bool))
    phi = rng.uniform(-0.5, 0.5, n)
    moved = p * np.exp(phi[:, None] - phi[None, :])

    def q(success: np.ndarray) -> np.ndarray:
        w = choice_weights(success, best_chains(success, horizon - 1).value)
        return w / np.maximum(w.sum(axis=3, keepdims=True), 1e-300)

    assert_allclose(q(moved), q(p), atol=1e-12)


def _walks(q: np.ndarray, start: int, goal: int, horizon: int, count: int,
           rng: np.random.Generator) -> list[tuple[int, ...]]:
    """Walks of q (N, N, N) from start kept when they reach the goal within the horizon."""
    kept = []
    while len(kept) < count:
        walk = [start]
        while walk[-1] != goal and len(walk) <= horizon:
            walk.append(int(rng.choice(len(q), p=q[walk[-1], goal])))
        if walk[-1] == goal:
            kept.append(tuple(walk))
    return kept


def test_map_recovers_the_plans_and_most_of_the_p_of_humans_choosing_by_q_star() -> None:
    """Humans choosing by q ~ Q*(p_true) where the expert misjudged three moves: from 1500
    demonstrations the inferred p is closer to p_true than the expert's, and plans by it
    are p_true's best chains."""
    n, horizon = 5, 3
    rng = np.random.default_rng(3)
    classes = rng.choice([0.2, 0.8], (n, n))
    expert = success_tensor(classes, np.ones((1, n), dtype=bool))
    truth = expert.copy()
    misjudged = ([0, 1, 3], [4, 2, 0])
    truth[0][misjudged] = 1.0 - expert[0][misjudged]  # easy for complex and back
    q = _reference_q(truth[0], horizon)
    walks = [w for s, f in itertools.permutations(range(n), 2)
             for w in _walks(q, s, f, horizon, 75, rng)]
    counts = count_tensor([(0, o) for w in walks for o in observations(w, horizon)], 1, n)
    found = infer_success(expert, counts, horizon)
    off = ~np.eye(n, dtype=bool)
    assert np.abs(found.p - truth)[0][off].mean() < 0.5 * np.abs(expert - truth)[0][off].mean()
    _, gradient = log_posterior(found.p, found.free, np.where(off, expert, 0.0),
                                DemonstrationData.of(counts), horizon)
    assert np.abs(gradient).max() < 1e-2  # stationary: the ascent converged
    for s, f in itertools.permutations(range(n), 2):
        inferred = best_chains(found.p, horizon)
        here = s
        success = 1.0
        for r in range(horizon, 0, -1):
            there = inferred.moves[r - 1, 0, here, f]
            success *= truth[0, here, there]
            here = there
        assert_allclose(success, reach_values(truth, horizon)[0, s, f])
    # Where the data disagree: the misjudged moves, flagged against the expert.
    flagged = found.disagrees(np.where(off, expert, 0.0))[0]
    assert flagged[misjudged].all()
    assert flagged.sum() <= 5


def test_without_demonstrations_p_is_the_experts_and_its_spread_the_priors() -> None:
    expert = success_tensor(np.array([[0, 0.8, 0.2], [0.2, 0, 0], [0.8, 0.8, 0]]),
                            np.ones((1, 3), dtype=bool))
    prior = SuccessPrior(strength=30.0, doubt=0.0)
    found = infer_success(expert, np.zeros((1, 3, 3, 3), dtype=np.int64), 3, prior)
    assert_allclose(found.p, expert, atol=1e-6)
    assert_array_equal(found.free[0], expert[0] * ~np.eye(3, dtype=bool) > 0)
    p = expert[found.free]
    assert_allclose(found.logit_sd[found.free], 1 / np.sqrt(30 * p * (1 - p)), rtol=1e-6)
    assert not found.disagrees(np.where(np.eye(3, dtype=bool), 0.0, expert)).any()


def test_a_move_the_expert_calls_impossible_gets_its_p_from_the_demonstrations() -> None:
    expert = success_tensor(np.array([[0, 0.8, 0], [0.8, 0, 0.8], [0.8, 0.8, 0]]),
                            np.ones((1, 3), dtype=bool))
    made = [(0, 2)] * 30 + [(0, 1, 2)] * 10
    counts = count_tensor([(0, o) for w in made for o in observations(w, 3)], 1, 3)
    found = infer_success(expert, counts, 3)
    assert found.free[0, 0, 2]
    # Humans go straight three times in four against a 0.8 * 0.8 detour: p(0 -> 2) above 0.64.
    assert found.p[0, 0, 2] > 0.64
    assert found.disagrees(np.where(np.eye(3, dtype=bool), 0.0, expert))[0, 0, 2]


@pytest.mark.parametrize("strength, doubt", [(0.0, 0.2), (30.0, 1.0), (30.0, -0.1)])
def test_a_prior_outside_its_range_is_refused(strength, doubt) -> None:
    with pytest.raises(ValueError):
        SuccessPrior(strength=strength, doubt=doubt)


def test_the_lab_model_of_the_inferred_p_re_infers_only_the_objects_demonstrated_since() -> None:
    p = np.array([[0, 0.8, 0.2, 0], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0, 0.2, 0.8, 0]])
    expert = build_lab_model(transition_p=p, feasible=np.ones((2, 4), dtype=bool), horizon=3,
                             prior_strength=30.0)
    first = expert.with_demonstrations({0: observations((0, 3), 3) * 5,
                                        1: observations((1, 3), 3) * 5})
    inference, model = inferred_lab_model(first)
    assert inference.p[0, 0, 3] > 0 and inference.p[1, 1, 3] > 0.2  # shown to be possible
    assert_allclose(model.success, inference.p)
    assert_allclose(model.prior.q, infer_then_plan(first), atol=1e-6)  # one ascent or two
    later = first.with_observations(1, observations((2, 0), 3))
    again, _ = inferred_lab_model(later)
    kept = ("success-inference", SuccessPrior())
    assert later.derived(0, kept, lambda: None) is first.derived(0, kept, lambda: None)
    assert_array_equal(again.p[0], inference.p[0])
    assert not np.array_equal(again.p[1], inference.p[1])
    untouched, _ = inferred_lab_model(expert)
    assert_allclose(untouched.p, expert.success)


def infer_then_plan(model) -> np.ndarray:
    """q0 of the p inferred from the model's counts, computed directly (eqs. 13-16)."""
    found = infer_success(model.success, model.counts, model.horizon)
    return build_lab_model(transition_p=found.p, feasible=np.ones(found.p.shape[:2], dtype=bool),
                           horizon=model.horizon, prior_strength=30.0).prior.q
