"""When to stop: whether the last recordings changed the plans, the expected plan agreement,
and the expected plan changes of the best next query and of the next batch, per object, with
the lab strategy's queries."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.model.active.scores import object_plans
from app.model.active.stopping import (
    DEFAULT_STOP_THRESHOLD,
    changed_plans,
    leading_probabilities,
    posterior_plan_agreement,
    stopping_advice,
)
from app.model.active.strategies import (
    QUEUE_STRATEGIES,
    ObjectBelief,
    object_belief,
    queue_strategy,
    rank_queries,
)
from app.model.lab import build_lab_model
from app.model.learning import Observation

# Three grasps, D = 2, moves 0 -> 1, 1 -> 2 (p = 0.8) and 0 -> 2 (p = 0.64), nothing back. Only
# the parent set (0, goal 2) has a choice, and an even one: q0 = (0, 0.8 * 0.8, 0.64) / 1.28 =
# (0, 1/2, 1/2) (eq. 16), so with h_i = 30 its Dirichlet is (15, 15). The one plan through it
# (0 -> 2) takes one of the two; one more observation of the other puts it ahead: a flip with
# probability 1/2. Object 1 allows grasp 0 only: nothing to ask.
_P = np.array([[0, 0.8, 0.64], [0, 0, 0.8], [0, 0, 0]])
_FEASIBLE = np.array([[True, True, True], [True, False, False]])


def _hand_solved(counts=None):
    return build_lab_model(transition_p=_P, feasible=_FEASIBLE, horizon=2, prior_strength=30.0,
                           counts=counts)


def test_advice_on_a_hand_solved_model() -> None:
    model = _hand_solved()
    advice = stopping_advice(model, 0, strategy_name="expected-plan-change", batch=5)
    assert advice.best_query == (0, 2)
    assert_allclose([advice.best_plan_changes, advice.most_plan_changes], 0.5, rtol=1e-12)
    assert advice.batch == ((0, 2), (0, 1), (1, 2))  # the zero values by state, then goal
    assert_allclose(advice.batch_plan_changes, 0.5, rtol=1e-12)
    assert not advice.stop and advice.threshold == DEFAULT_STOP_THRESHOLD
    assert advice.strategy == "expected-plan-change"
    assert advice.changed is None and advice.pairs == 3  # no earlier model: go on
    nothing = stopping_advice(model, 1, strategy_name="entropy")
    assert nothing.best_query is None and nothing.batch == () and nothing.stop


def test_one_recording_cannot_flip_moves_more_than_one_count_apart() -> None:
    counts = np.zeros((2, 3, 3, 3), dtype=np.int64)
    counts[0, 0, 2, 2] = 2  # (15, 17): observing grasp 1 only ties them
    advice = stopping_advice(_hand_solved(counts), 0, strategy_name="expected-plan-change")
    assert advice.most_plan_changes == 0.0


def _model(counts=None):
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    feasible = np.ones((2, 4), dtype=bool)
    feasible[1, 1:] = False
    return build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0,
                           counts=counts)


def test_the_advice_stops_once_the_last_recordings_left_the_plans_as_they_were() -> None:
    model = _model()
    # Many recordings, each parent set's moves at least 2 counts apart (no exact split left).
    counts = np.rint(2000 * model.prior.q).astype(np.int64)
    counts += np.where(counts > 0, 2 * np.arange(4), 0)
    settled = _model(counts)
    more = [Observation(0, 3, 1)] * 3  # the plans' own moves, once more
    after = settled.with_observations(0, more)
    advice = stopping_advice(after, 0, strategy_name="expected-plan-change", earlier=settled,
                             window=3)
    assert (advice.changed, advice.pairs, advice.window) == (0, 12, 3) and advice.stop
    # Against the prior the same counts moved plans (0 -> 3's first move and more).
    moved = stopping_advice(settled, 0, strategy_name="expected-plan-change", earlier=model)
    assert moved.changed == changed_plans(settled, model, 0)[0] > 0.01 * 12
    assert not moved.stop
    assert stopping_advice(settled, 0, strategy_name="expected-plan-change", earlier=model,
                           most_changed=1.0).stop


def test_changed_plans_counts_the_pairs_whose_generated_plan_differs() -> None:
    model = _model()
    counts = np.zeros((2, 4, 4, 4), dtype=np.int64)
    counts[0, 0, 3, 1] = 200  # from 0 to 3 the humans go through 1
    learned = _model(counts)
    before, after = object_plans(model, 0), object_plans(learned, 0)
    differ = sum(not np.array_equal(before[f, s], after[f, s])
                 for s in range(4) for f in range(4) if s != f)
    assert changed_plans(learned, model, 0) == (differ, 12)
    assert 1 <= differ and changed_plans(model, model, 0) == (0, 12)


def _beta_above_half(a: int, b: int) -> float:
    """P(Beta(a, b) > 1/2) for integers: P(Binomial(a + b - 1, 1/2) < a)."""
    n = a + b - 1
    return sum(math.comb(n, k) for k in range(a)) / 2**n


@pytest.mark.parametrize("a, b", [(1, 1), (3, 1), (2, 5), (12, 9)])
def test_the_leading_move_probability_of_two_moves_is_the_beta_tail(a: int, b: int) -> None:
    found = leading_probabilities(np.array([[a, b, 0.0]], dtype=float), np.array([0]),
                                  draws=40_000)
    assert_allclose(found, [_beta_above_half(a, b)], atol=0.01)
    assert leading_probabilities(np.array([[a, b, 0.0]]), np.array([2]))[0] == 0.0


def test_expected_plan_agreement_multiplies_the_plans_steps() -> None:
    # Goal 2 only: pair (0, 2) plans 0 -> 1 -> 2, pair (1, 2) plans 1 -> 2; the set (1, 2) has
    # one possible move (probability 1), the set (0, 2) Dir(6, 2) over moves 1 and 2.
    alpha = np.zeros((3, 3, 3))
    alpha[0, 2, [1, 2]] = 6.0, 2.0
    alpha[1, 2, 2] = 4.0
    decided = np.zeros((3, 3), dtype=bool)
    decided[[0, 1], 2] = True
    chains = np.full((3, 3, 4), -1)
    chains[2, 0, :3] = 0, 1, 2
    chains[2, 1, :2] = 1, 2
    belief = ObjectBelief(alpha=alpha, decided=decided, horizon=3)
    found = posterior_plan_agreement(belief, chains, draws=40_000)
    assert_allclose(found, (_beta_above_half(6, 2) + 1.0) / 2, atol=0.01)
    chains[2, 1, :2] = 1, 0  # a chain that misses its goal never agrees
    assert_allclose(posterior_plan_agreement(belief, chains, draws=40_000),
                    _beta_above_half(6, 2) / 2, atol=0.01)


def test_expected_plan_agreement_grows_with_recordings_of_the_plans_moves() -> None:
    model = _model()
    counts = np.rint(200 * model.prior.q).astype(np.int64)
    before = posterior_plan_agreement(object_belief(model, 0), object_plans(model, 0))
    learned = _model(counts + np.where(counts > 0, 5 * np.arange(4), 0))
    after = posterior_plan_agreement(object_belief(learned, 0), object_plans(learned, 0))
    assert 0 < before < after <= 1


@pytest.mark.parametrize("name", QUEUE_STRATEGIES)
def test_the_advice_names_the_queries_the_queue_would_give(name: str) -> None:
    model = _model()
    advice = stopping_advice(model, 0, strategy_name=name, batch=4)
    queue = rank_queries(model, name, np.random.default_rng(0), objects=[0])
    assert advice.best_query == (int(queue.state[0]), int(queue.goal[0]))
    chosen = queue_strategy(name, 4).select(model, np.random.default_rng(0), objects=[0])
    assert advice.batch == tuple((s, g) for _, s, g in chosen)


def test_bad_threshold_and_strategy_are_refused() -> None:
    with pytest.raises(ValueError, match="threshold"):
        stopping_advice(_model(), 0, strategy_name="entropy", threshold=-1.0)
    with pytest.raises(ValueError, match="most_changed"):
        stopping_advice(_model(), 0, strategy_name="entropy", most_changed=1.5)
    with pytest.raises(ValueError, match="expected-plan-change"):
        stopping_advice(_model(), 0, strategy_name="random")
