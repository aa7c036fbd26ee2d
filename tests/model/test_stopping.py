"""When to stop: expected plan changes of the best next query and of the next batch, per
object, with the lab strategy's queries."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.model.lab import build_lab_model
from app.model.stopping import DEFAULT_STOP_THRESHOLD, stopping_advice
from app.model.strategies import QUEUE_STRATEGIES, queue_strategy, rank_queries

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
    kwargs = {"strategy_name": "entropy"}
    assert stopping_advice(model, 0, threshold=0.51, **kwargs).stop
    assert not stopping_advice(model, 0, threshold=0.49, **kwargs).stop
    nothing = stopping_advice(model, 1, **kwargs)
    assert nothing.best_query is None and nothing.batch == () and nothing.stop


def test_one_recording_cannot_flip_moves_more_than_one_count_apart() -> None:
    counts = np.zeros((2, 3, 3, 3), dtype=np.int64)
    counts[0, 0, 2, 2] = 2  # (15, 17): observing grasp 1 only ties them
    advice = stopping_advice(_hand_solved(counts), 0, strategy_name="expected-plan-change")
    assert advice.most_plan_changes == 0.0 and advice.stop


def _model(counts=None):
    p = np.array([[0, 0.8, 0.2, 0.8], [0.8, 0, 0.8, 0.2], [0.2, 0.8, 0, 0.8], [0.8, 0.2, 0.8, 0]])
    feasible = np.ones((2, 4), dtype=bool)
    feasible[1, 1:] = False
    return build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0,
                           counts=counts)


def test_recording_enough_recommends_stopping() -> None:
    model = _model()
    # Many recordings, each parent set's moves at least 2 counts apart (no exact split left).
    counts = np.rint(2000 * model.prior.q).astype(np.int64)
    counts += np.where(counts > 0, 2 * np.arange(4), 0)
    before = stopping_advice(model, 0, strategy_name="expected-plan-change")
    after = stopping_advice(_model(counts), 0, strategy_name="expected-plan-change")
    assert before.most_plan_changes > DEFAULT_STOP_THRESHOLD and not before.stop
    assert after.most_plan_changes == 0.0 and after.stop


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
    with pytest.raises(ValueError, match="expected-plan-change"):
        stopping_advice(_model(), 0, strategy_name="random")
