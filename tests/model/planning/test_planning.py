"""Planning: exact k-best chains (against enumeration of all chains) and sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from app.model import baseline
from app.model.mdp import action_values
from app.model.planning.kbest import SliceRows, best_sequences, planned_sequences
from app.model.planning.sampling import sample_sequences
from app.model.planning.table import (
    PLAN_ORDERS,
    choice_ratios,
    generated_chains,
    plan_table,
    plannable,
    ranking_weights,
)
from app.model.policy import initial_policy
from tests.model.plans import assert_plans_match_enumeration
from tests.model.strategies import success_tensors

# The policy's most probable first move is 0 -> 2 (0.55), but from 2 the goal is hard to reach:
# the chain of highest policy probability is 0 -> 1 -> 3 (0.45 * 1.0).
_TRAP = np.array([
    [0.0, 0.45, 0.55, 0.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.1, 0.0, 0.3],  # from 2 the goal is hard to reach
    [0.0, 0.0, 0.0, 0.0],
])


def test_policy_order_generates_then_lists_what_strays_least() -> None:
    """The paper's generation follows the policy's most probable moves (II-D, eq. 16)."""
    planned = best_sequences(_TRAP, np.ones((4, 4)), start=0, goal=3, horizon=5, k=3)
    assert [s.grasps for s in planned] == [(0, 2, 3), (0, 1, 3), (0, 2, 1, 3)]
    assert_allclose([s.choice_score for s in planned], [1.0, 0.45 / 0.55, 0.1 / 0.3])
    assert_allclose([s.policy_probability for s in planned], [0.165, 0.45, 0.055])


def test_likelihood_order_is_exact_not_greedy() -> None:
    best = best_sequences(_TRAP, np.ones((4, 4)), 0, 3, horizon=5, k=3, order="likelihood")
    assert [s.grasps for s in best] == [(0, 1, 3), (0, 2, 3), (0, 2, 1, 3)]
    assert_allclose([s.policy_probability for s in best], [0.45, 0.165, 0.055])


def test_success_order_ranks_by_the_product_of_p_over_chains_the_policy_makes() -> None:
    success = np.array([[1, 0.8, 0.2, 0.9], [0, 1, 0, 0.8], [0, 0.8, 1, 0.2], [0, 0, 0, 1.0]])
    planned = best_sequences(_TRAP, success, 0, 3, horizon=5, k=3, order="success")
    # 0 -> 3 directly (0.9) is not a move of the policy (W = 0): it is never planned.
    assert [s.grasps for s in planned] == [(0, 1, 3), (0, 2, 1, 3), (0, 2, 3)]
    assert_allclose([s.success_probability for s in planned], [0.64, 0.128, 0.04])


def test_generation_never_repeats_a_grasp_and_keeps_the_goal_in_reach() -> None:
    # From 1 the likeliest move goes back to 0, and 2 cannot reach the goal in the 1 move left.
    weights = np.array([
        [0.0, 0.6, 0.0, 0.0, 0.4],
        [0.7, 0.0, 0.2, 0.1, 0.0],
        [0.0, 0.0, 0.0, 0.5, 0.5],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
    ])
    [first] = best_sequences(weights, np.ones((5, 5)), 0, 3, horizon=2)
    assert first.grasps == (0, 1, 3)
    assert first.choice_score == pytest.approx(0.1 / 0.7)
    [longer] = best_sequences(weights, np.ones((5, 5)), 0, 3, horizon=3)
    assert longer.grasps == (0, 1, 2, 3)


def test_generation_breaks_ties_by_success_then_likelihood_of_the_rest_then_by_grasp() -> None:
    weights = np.array([
        [0.0, 0.4, 0.4, 0.0, 0.2],
        [0.0, 0.0, 0.0, 0.6, 0.4],
        [0.0, 0.0, 0.0, 0.6, 0.4],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
    ])
    success = np.ones((5, 5))
    goal = 3
    assert best_sequences(weights, success, 0, goal, 3)[0].grasps == (0, 1, 3)  # lower grasp
    success[1, 3] = 0.5
    assert best_sequences(weights, success, 0, goal, 3)[0].grasps == (0, 2, 3)  # surer rest
    success[1, 3] = 1.0
    weights[1] = [0.0, 0.0, 0.0, 0.9, 0.1]  # from 1 the policy is surer of its way
    weights[2] = [0.0, 0.0, 0.0, 0.5, 0.5]
    assert best_sequences(weights, success, 0, goal, 3)[0].grasps == (0, 1, 3)
    weights[[1, 2]] = weights[[2, 1]]
    assert best_sequences(weights, success, 0, goal, 3)[0].grasps == (0, 2, 3)


def test_horizon_limits_the_number_of_moves() -> None:
    chain = np.diag(np.ones(5), k=1)  # 0 -> 1 -> ... -> 5 only
    assert best_sequences(chain, np.ones((6, 6)), 0, 5, horizon=4) == []
    assert best_sequences(chain, np.ones((6, 6)), 0, 5, horizon=5)[0].grasps == (0, 1, 2, 3, 4, 5)


def test_an_alternative_tied_with_the_last_one_kept_is_weighed_by_the_tie_rule() -> None:
    """0 -> 2 -> 3 falls short of 0 -> 1 -> 3 by a relative 1e-12, within TIE_TOLERANCE: the
    surer of the two is the one alternative, though the search meets the other first."""
    weights = np.zeros((4, 4))
    weights[0, 3], weights[0, 1], weights[1, 3] = 0.9, 0.5, 0.6
    weights[0, 2], weights[2, 3] = 0.6, 0.5 * (1.0 - 1e-12)
    success = np.full((4, 4), 0.5)
    success[2, 3] = 0.9
    planned = best_sequences(weights, success, 0, 3, horizon=2, k=2, order="likelihood")
    assert [s.grasps for s in planned] == [(0, 3), (0, 2, 3)]
    assert_plans_match_enumeration(planned, weights, success, 0, 3, 2, 2, "likelihood")


def test_start_equal_to_goal_is_the_one_grasp_sequence() -> None:
    [only] = best_sequences(_TRAP, np.ones((4, 4)), 2, 2, horizon=5, k=3)
    assert only.grasps == (2,) and only.policy_probability == 1.0


def test_no_chain_gives_no_sequence() -> None:
    assert best_sequences(_TRAP, np.ones((4, 4)), 3, 0, horizon=5) == []


def test_k_must_be_positive() -> None:
    with pytest.raises(ValueError):
        best_sequences(_TRAP, np.ones((4, 4)), 0, 3, horizon=5, k=0)


@settings(max_examples=80, deadline=None)
@given(success_tensors(max_objects=1, max_grasps=6), st.integers(1, 4), st.integers(1, 6),
       st.sampled_from(PLAN_ORDERS), st.booleans(), st.data())
def test_every_order_equals_enumeration_of_all_chains(success, horizon, k, order, random_weights,
                                                      data) -> None:
    n = success.shape[1]
    start = data.draw(st.integers(0, n - 1))
    goal = data.draw(st.integers(0, n - 1).filter(lambda g: g != start))
    if random_weights:  # any weights <= 1, ties included, not only a policy's
        weights = data.draw(arrays(np.float64, (n, n), elements=st.sampled_from(
            [0.0, 0.0, 0.25, 0.5, 1.0]) | st.floats(0.0, 1.0, width=32)))
    else:
        weights = initial_policy(action_values(success, horizon)).q[0, :, goal, :]
    planned = best_sequences(weights, success[0], start, goal, horizon, k, order=order)
    assert_plans_match_enumeration(planned, weights, success[0], start, goal, horizon, k, order)


@settings(max_examples=60, deadline=None)
@given(success_tensors(max_objects=1, max_grasps=6), st.integers(1, 4),
       st.sampled_from(PLAN_ORDERS), st.data())
def test_queries_sharing_a_slice_s_rows_each_equal_enumeration(success, horizon, order,
                                                               data) -> None:
    """The continuations a slice's queries list are shared by the next ones (any start, any k,
    in any order): each answer is still the enumeration's, as from fresh rows."""
    n = success.shape[1]
    goal = data.draw(st.integers(0, n - 1))
    weights = data.draw(arrays(np.float64, (n, n), elements=st.sampled_from(
        [0.0, 0.0, 0.25, 0.5, 1.0]) | st.floats(0.0, 1.0, width=32)))
    table = plan_table(weights[None], success[:1], np.array([goal]), horizon, order)
    rows = SliceRows(weights, success[0])
    queries = data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(1, 8)),
                                 min_size=1, max_size=12))
    for start, k in queries:
        planned = planned_sequences(lambda: rows, table, 0, start, goal, k, order)
        assert_plans_match_enumeration(planned, weights, success[0], start, goal, horizon, k,
                                       order)


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 7), st.integers(1, 4), st.data())
def test_generation_of_a_whole_stack_equals_the_step_by_step_reference(n, horizon, data) -> None:
    """Every (goal, start) of a stack at once, including the rows where the best completion
    ignoring the chain runs through it (sparse, tied weights make those common)."""
    values = st.sampled_from([0.0, 0.0, 0.0, 0.25, 0.5, 1.0]) | st.floats(0.0, 1.0, width=32)
    # fill=nothing: every element drawn, not most of them one fill value.
    weights = data.draw(arrays(np.float64, (n, n, n), elements=values, fill=st.nothing()))
    success = data.draw(arrays(np.float64, (n, n), elements=values, fill=st.nothing()))
    goals = np.arange(n)
    pays = np.broadcast_to(success, weights.shape)
    chains = generated_chains(plannable(weights, pays), pays, goals, horizon)
    for goal in goals:
        for start in range(n):
            expected = baseline.generated_chain(weights[goal], success, start, goal, horizon)
            found = [int(g) for g in chains[goal, start] if g >= 0]
            assert tuple(found) == (expected or (start,))


def test_sampling_is_seeded_and_follows_the_policy() -> None:
    first = sample_sequences(_TRAP, 0, 3, horizon=5, n=20000, rng=np.random.default_rng(7))
    again = sample_sequences(_TRAP, 0, 3, horizon=5, n=20000, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(first.grasps, again.grasps)
    chains = first.chains()
    frequency = chains.count((0, 1, 3)) / len(chains)
    assert abs(frequency - 0.45) < 0.02
    assert all(c[0] == 0 for c in chains)
    for chain, reached in zip(chains, first.reached_goal):
        assert reached == (chain[-1] == 3)
        assert len(chain) <= 6
        assert all(_TRAP[a, b] > 0 for a, b in zip(chain, chain[1:]))


def test_sampling_stops_where_the_policy_has_no_distribution() -> None:
    weights = np.array([[0, 1.0, 0], [0, 0, 0], [0, 0, 0]])
    sampled = sample_sequences(weights, 0, 2, horizon=5, n=3, rng=np.random.default_rng(0))
    assert sampled.chains() == [(0, 1)] * 3
    assert not sampled.reached_goal.any()


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 6).flatmap(lambda n: st.tuples(
    arrays(np.float64, (n, n), elements=st.sampled_from([0.0, 0.25, 1.0]) | st.floats(0.0, 1.0)),
    arrays(np.float64, (n, n), elements=st.sampled_from([0.0, 0.2, 0.8]) | st.floats(0.0, 1.0)),
)))
def test_slice_rows_equal_the_array_functions_exactly(matrices) -> None:
    """The rows are those of the plannable moves: a move that fails (P = 0) is none."""
    drawn, success = matrices
    n = len(drawn)
    rows = SliceRows(drawn, success)
    weights = plannable(drawn, success)
    ratios = choice_ratios(weights)
    for order in PLAN_ORDERS:
        rank = ranking_weights(order, weights, success)
        for i in range(n):
            assert rows.moves(order, i) == {j: rank[i, j] for j in range(n) if rank[i, j] > 0}
    for chain in [(0, 1), (1, 0), (0, 1, 0), tuple(range(n))]:
        scored = rows.score(chain)
        steps = list(zip(chain, chain[1:]))
        assert scored.grasps == chain
        assert scored.policy_probability == math.prod([weights[a, b] for a, b in steps])
        assert scored.success_probability == math.prod([success[a, b] for a, b in steps])
        assert scored.choice_score == math.prod([ratios[a, b] for a, b in steps])


def test_no_plan_takes_a_move_that_fails() -> None:
    """A novel move (humans made it, the expert's class says p = 0) may be the policy's most
    probable: every order plans around it, and lists nothing when only it reaches the goal."""
    weights = np.array([[0, 0.1, 0.9], [0, 0, 1.0], [0, 0, 0]])  # 0 -> 2 direct is likeliest
    success = np.array([[1, 0.8, 0.0], [0, 1, 0.8], [0, 0, 1]])  # ... and fails
    for order in PLAN_ORDERS:
        planned = best_sequences(weights, success, 0, 2, 2, 3, order=order)
        assert [s.grasps for s in planned] == [(0, 1, 2)]
        assert planned[0].success_probability == 0.8 * 0.8
    only_failing = np.array([[1, 0.0, 0.0], [0, 1, 0.8], [0, 0, 1]])
    for order in PLAN_ORDERS:
        assert best_sequences(weights, only_failing, 0, 2, 2, 3, order=order) == []
