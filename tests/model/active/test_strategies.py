"""Query strategies: Tong & Koller's expected KL reduction in closed form, path gains, batches."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model.active.entropy import rank_parent_sets
from app.model.active.scores import (
    dirichlet_parameters,
    expected_kl_reduction,
    expected_plan_changes,
    expected_visits,
    flip_probabilities,
    margins,
    object_plans,
    overtaking_moves,
    path_gain,
    plan_traffic,
)
from app.model.active.strategies import (
    BASE_STRATEGIES,
    DEFAULT_QUEUE_STRATEGY,
    QUEUE_STRATEGIES,
    STRATEGY_NAMES,
    joint_queries,
    kl_path_values,
    kl_values,
    object_belief,
    plan_change_ahead_values,
    plan_change_values,
    queue_strategy,
    rank_queries,
    strategy,
)
from app.model.lab import build_lab_model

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


@pytest.mark.parametrize("alpha", [[1e-310, 2.0], [5e-324, 1.0], [5e-324, 5e-324, 3.0]])
def test_expected_kl_reduction_is_finite_for_subnormal_pseudo_counts(alpha: list[float]) -> None:
    """A tiny prior strength (PUT /settings allows any >= 0) gives subnormal alphas: 1 / alpha
    overflows, the score must not (found by the long schemathesis run: a null score)."""
    reduction = expected_kl_reduction(np.array(alpha))
    assert np.isfinite(reduction) and reduction >= 0.0


@pytest.mark.parametrize("boundary", [2.0**-1024, np.nextafter(2.0**-1024, 0.0),
                                      np.nextafter(2.0**-1024, 1.0)])
def test_expected_kl_reduction_is_finite_where_the_reciprocal_just_overflows(
        boundary: float) -> None:
    """1 / 2^-1024 (= 1 / float max, rounded) overflows: a prior strength of 2^-1023 spread over
    two equally likely moves scored inf, a null score in GET /queries/next. Such
    tiny pseudo-counts weigh nothing: the reduction is that of no observation yet, ln K."""
    for alpha in ([boundary, boundary], [boundary, boundary, boundary]):
        assert_allclose(expected_kl_reduction(np.array(alpha)), math.log(len(alpha)),
                        rtol=1e-3)
    assert np.isfinite(expected_kl_reduction(np.array([boundary, 1.0])))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(min_value=0.0, max_value=2e6, allow_subnormal=True), min_size=2,
                max_size=33))
def test_expected_kl_reduction_is_finite_and_non_negative(alpha: list[float]) -> None:
    reduction = expected_kl_reduction(np.array(alpha))
    assert np.isfinite(reduction) and reduction >= 0.0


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


def test_path_kl_values_are_zero_outside_decided_parent_sets() -> None:
    p = np.array([[0, 0.8, 0], [0.8, 0, 0.2], [0, 0, 0]])
    model = _model(p)
    gains = kl_path_values(object_belief(model, 0, plans=False))
    assert np.all(gains[~model.learned.decided[0]] == 0)
    assert np.all(gains[model.learned.decided[0]] >= 0)
    # A single possible move teaches nothing; a choice does.
    choice = (model.learned.q[0] > 0).sum(axis=-1) >= 2
    assert choice.any() and np.all(gains[choice] > 0)


def test_rankings_are_best_first_ties_by_object_state_goal() -> None:
    model = _model(np.full((3, 3), 0.8), 2)
    ranked = rank_queries(model, "margin", np.random.default_rng(0))
    keys = list(zip(-ranked.score, ranked.object_index, ranked.state, ranked.goal, strict=True))
    assert keys == sorted(keys) and len(ranked) == int(model.learned.decided.sum())
    with pytest.raises(ValueError, match="batch size"):
        strategy("batch-margin").select(model, np.random.default_rng(0), 0)
    with pytest.raises(ValueError, match="unknown strategy"):
        rank_queries(model, "joint-margin", np.random.default_rng(0))


@settings(max_examples=30, deadline=None)
@given(_P, st.integers(1, 12))
def test_entropy_batch_is_the_paper_ranking(p: np.ndarray, k: int) -> None:
    model = _model(p)
    ranked = rank_parent_sets(model.learned, 0)
    chosen = strategy("batch-entropy", batch=k).select(model, np.random.default_rng(0))
    assert chosen == [(0, s, g) for s, g in zip(ranked.state[:k].tolist(),
                                                ranked.goal[:k].tolist(), strict=True)]


@settings(max_examples=30, deadline=None)
@given(_P, st.sampled_from(STRATEGY_NAMES))
def test_every_strategy_picks_distinct_decided_parent_sets(p: np.ndarray, name: str) -> None:
    model = _model(p)
    chosen = strategy(name, batch=5).select(model, np.random.default_rng(1))
    decided = int(model.learned.decided[0].sum())
    expected = min(decided, 5 if name.startswith(("batch-", "joint-")) else 1)
    assert len(chosen) == len(set(chosen)) == expected
    assert all(m == 0 and model.learned.decided[0, s, g] for m, s, g in chosen)


def test_expected_kl_prefers_the_less_recorded_parent_set() -> None:
    p = np.full((3, 3), 0.8)
    counts = np.zeros((1, 3, 3, 3), dtype=np.int64)
    model = _model(p, 2, counts)
    first = strategy("expected-kl").select(model, np.random.default_rng(0))[0]
    counts[0, first[1], first[2], [g for g in range(3) if g != first[1]]] = 50
    recorded = _model(p, 2, counts)
    assert strategy("expected-kl").select(recorded, np.random.default_rng(0))[0] != first


def test_unknown_strategy_names_the_allowed_ones() -> None:
    with pytest.raises(ValueError, match="batch-entropy"):
        strategy("greedy")
    assert strategy("batch-random", batch=7).batch == 7
    assert strategy("random", batch=7).batch == 1


_ROWS = arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(2, 5)),
               elements=st.sampled_from([0.0, 0.0, 0.1, 0.25, 0.25, 0.5]) | st.floats(0, 1))


@settings(max_examples=60, deadline=None)
@given(_ROWS)
def test_margins_are_the_gap_between_the_two_most_probable_moves(rows: np.ndarray) -> None:
    n = rows.shape[1]
    q = np.broadcast_to(rows[:, None, :], (len(rows), n, n)).copy()  # same row at every state
    gaps = margins(q)
    for m, i in itertools.product(range(len(rows)), range(n)):
        moves = sorted((q[m, i, j] for j in range(n) if j != i), reverse=True) + [0.0]
        assert gaps[m, i] == pytest.approx(moves[0] - moves[1])


def _flip_reference(alpha: list[float]) -> list[float]:
    total = sum(alpha)
    level = [a * (1 + 1e-9) for a in alpha]
    return [0.0 if a_c == 0 else sum(a_k / total for k, a_k in enumerate(alpha)
                                     if k != c and a_k <= level[c] < a_k + 1)
            for c, a_c in enumerate(alpha)]


@settings(max_examples=60, deadline=None)
@given(_ALPHAS)
def test_flip_probabilities_match_the_reference(alpha: np.ndarray) -> None:
    if alpha.sum() == 0:
        assert np.all(flip_probabilities(alpha) == 0)
        return
    assert_allclose(flip_probabilities(alpha), _flip_reference(alpha.tolist()), atol=1e-12)


@pytest.mark.parametrize("alpha, traffic", [
    ([10.0, 10.0, 0.5], [3.0, 0.0, 0.0]),      # a tie: observing the other move flips
    ([12.0, 11.4, 2.0, 0.2], [2.0, 1.0, 0.0, 0.0]),  # a plan that may not take 0 takes 1
    ([30.0, 5.0], [4.0, 0.0]),                 # settled: nothing flips
])
def test_expected_plan_changes_monte_carlo(alpha, traffic) -> None:
    # Draw theta ~ Dir(alpha), the next observation k ~ theta; count the plans whose move c has
    # a move strictly above it after alpha + e_k that was not before.
    rng = np.random.default_rng(3)
    a, plans = np.array(alpha), np.array(traffic)
    theta = rng.dirichlet(a, size=200_000)
    k = (theta.cumsum(axis=1) < rng.random(len(theta))[:, None]).sum(axis=1)
    after = a + np.eye(len(a))[k]
    changed = np.zeros(len(after))
    for c in np.flatnonzero(plans):
        before = np.delete(a, c) > a[c] * (1 + 1e-9)
        overtaken = ((np.delete(after, c, axis=1) > after[:, [c]] * (1 + 1e-9)) & ~before).any(1)
        changed += plans[c] * overtaken
    error = max(changed.std() / math.sqrt(len(changed)), 1e-3)
    assert abs(changed.mean() - expected_plan_changes(a, plans)) < 5 * error


@settings(max_examples=30, deadline=None)
@given(_P, st.integers(1, 3))
def test_plan_traffic_counts_the_moves_of_the_generated_plans(p: np.ndarray, horizon: int) -> None:
    model = _model(p, horizon)
    chains = object_plans(model, 0)
    decided = model.learned.decided[0]
    traffic = plan_traffic(chains, decided)
    expected = np.zeros((4, 4, 4))
    for start, goal in itertools.product(range(4), repeat=2):
        if decided[start, goal]:
            found = model.plan("learned", 0, start, goal)
            assert (not found and chains[goal, start, 1] < 0) or \
                tuple(g for g in chains[goal, start] if g >= 0) == found[0].grasps
            grasps = found[0].grasps if found else (start,)
            for a, b in itertools.pairwise(grasps):
                expected[a, goal, b] += 1
    assert_array_equal(traffic, expected)


@settings(max_examples=30, deadline=None)
@given(_P, st.integers(1, 3), st.integers(0, 3), st.integers(0, 3))
def test_expected_visits_equal_walk_enumeration(p, horizon, start, goal) -> None:
    q = _model(p, horizon).learned.q[0][:, goal, :]

    def visits(state: int, moves: int) -> np.ndarray:
        here = np.zeros(4)
        if moves == 0 or state == goal:
            return here
        here[state] = 1.0
        return here + sum(q[state, j] * visits(j, moves - 1) for j in range(4) if q[state, j])

    assert_allclose(expected_visits(q, start, goal, horizon), visits(start, horizon), atol=1e-12)


def test_a_belief_after_a_query_adds_its_expected_transitions() -> None:
    model = _model(np.full((3, 3), 0.8), 2)
    belief = object_belief(model, 0)
    after = belief.after(0, 2)
    added = after.alpha - belief.alpha
    assert_allclose(added.sum(axis=-1)[:, 2], expected_visits(belief.q[:, 2], 0, 2, 2))
    assert np.all(added[:, :2] == 0) and np.all(added[[0, 1, 2], :, [0, 1, 2]] == 0)
    assert np.all(kl_values(after)[0, 2] < kl_values(belief)[0, 2])


def test_joint_batches_spread_where_top_k_would_repeat_one_recording() -> None:
    # Two moves of the same class tie everywhere on this model: the top queries of a one-at-a-time
    # score pass through the same parent sets; chosen jointly, the batch goes elsewhere.
    p = np.array([[0, 0.8, 0.8, 0.8], [0.8, 0, 0.8, 0.8], [0.8, 0.8, 0, 0.8],
                  [0.8, 0.8, 0.8, 0]])
    model = _model(p, 3)
    rng = np.random.default_rng(0)
    top = [q[1:] for q in strategy("batch-expected-kl-path", batch=4).select(model, rng)]
    joint = [q[1:] for q in strategy("joint-expected-kl-path", batch=4).select(model, rng)]
    assert joint[0] == top[0] and len(set(joint)) == 4 and joint != top
    belief = object_belief(model, 0)
    assert joint == [q[1:] for q in joint_queries({0: belief}, "expected-kl-path", 4)]
    # The joint batch's value, each counted after the ones before it, beats the top k's.
    def batch_value(batch: list[tuple[int, int]]) -> float:
        value, state = 0.0, belief
        for query in batch:
            value += float(kl_path_values(state)[query])
            state = state.after(*query)
        return value
    assert batch_value(joint) >= batch_value(top)
    # Pending (leased) queries are not chosen again and count as recorded.
    later = joint_queries({0: belief}, "expected-kl-path", 3, pending={0: [joint[0]]})
    assert [q[1:] for q in later] == joint[1:]


def test_the_queue_offers_every_strategy_but_random() -> None:
    assert set(QUEUE_STRATEGIES) == set(BASE_STRATEGIES) - {"random"}
    assert DEFAULT_QUEUE_STRATEGY in QUEUE_STRATEGIES
    assert queue_strategy("entropy", 3).name == "batch-entropy"
    assert queue_strategy("expected-plan-change", 3).joint
    with pytest.raises(ValueError, match="margin"):
        queue_strategy("random")


def test_plan_change_ties_go_to_the_path_kl_value() -> None:
    # Every move of every parent set 3 counts ahead of the next: no single recording flips a
    # plan, so expected plan changes are 0 everywhere and the path KL value decides.
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    base = _model(p, 3)
    counts = np.rint(40 * base.prior.q).astype(np.int64)
    counts += np.where(counts > 0, 3 * np.arange(4), 0)
    counts[:, np.arange(4), :, np.arange(4)] = 0
    model = _model(p, 3, counts)
    assert np.all(plan_change_values(object_belief(model, 0)) == 0)
    rng = np.random.default_rng(0)
    by_plans = rank_queries(model, "expected-plan-change", rng)
    by_kl = rank_queries(model, "expected-kl-path", rng)
    assert by_plans.first(len(by_kl)) == by_kl.first(len(by_kl))
    assert strategy("joint-expected-plan-change", 3).select(model, rng) == \
        strategy("joint-expected-kl-path", 3).select(model, rng)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (4, 5), elements=st.sampled_from([0.0, 0.5, 1.0, 3.0, 3.5])
              | st.floats(0.01, 50.0), fill=st.nothing()),
       arrays(np.float64, (4, 5), elements=st.sampled_from([0.0, 1.0, 2.0]), fill=st.nothing()))
def test_overtaking_after_one_recording_is_the_flip_probability(alpha, traffic) -> None:
    assert_allclose(overtaking_moves(alpha, traffic, 1),
                    expected_plan_changes(alpha, traffic), atol=1e-12)


@pytest.mark.parametrize("alpha, traffic, recordings", [
    ([12.0, 9.0, 3.0, 0.5], [2.0, 1.0, 0.0, 0.0], 6),  # 3 counts behind: 6 recordings may do
    ([10.0, 10.0, 10.0], [1.0, 0.0, 0.0], 4),           # two rivals at once
    ([30.0, 5.0], [4.0, 0.0], 10),                      # settled: 25 counts behind
    ([2.0, 0.0, 1.0], [1.0, 0.0, 0.0], 3),              # a move nobody makes never overtakes
])
def test_overtaking_moves_monte_carlo(alpha, traffic, recordings) -> None:
    # Draw theta ~ Dir(alpha), then the next recordings' counts n ~ Multinomial(s, theta);
    # count, per plan move c, the moves not above it before and strictly above it after.
    rng = np.random.default_rng(5)
    a, plans = np.array(alpha), np.array(traffic)
    theta = rng.dirichlet(a, size=100_000)
    after = a + np.array([rng.multinomial(recordings, t) for t in theta])
    overtaking = np.zeros(len(after))
    for c in np.flatnonzero(plans):
        for k in range(len(a)):
            if k != c and a[k] <= a[c] * (1 + 1e-9):
                overtaking += plans[c] * (after[:, k] > after[:, c] * (1 + 1e-9))
    error = max(overtaking.std() / math.sqrt(len(overtaking)), 1e-3)
    expected = overtaking_moves(a[None], plans[None], recordings)[0]
    assert abs(overtaking.mean() - expected) < 5 * error


def test_looking_ahead_sees_plans_one_recording_cannot_change(monkeypatch) -> None:
    # The same model as above: no single recording flips a plan, several may.
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    base = _model(p, 3)
    counts = np.rint(40 * base.prior.q).astype(np.int64)
    counts += np.where(counts > 0, 3 * np.arange(4), 0)
    counts[:, np.arange(4), :, np.arange(4)] = 0
    belief = object_belief(_model(p, 3, counts), 0)
    assert plan_change_ahead_values(belief).max() > 0
    monkeypatch.setattr("app.model.active.strategies.LOOKAHEAD_RECORDINGS", 1)
    assert_allclose(plan_change_ahead_values(belief), plan_change_values(belief), atol=1e-12)
