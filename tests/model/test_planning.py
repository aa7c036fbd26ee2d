"""Planning: exact k-best chains (against enumeration of all chains) and sampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model import baseline
from app.model.mdp import action_values
from app.model.planning import best_sequences, sample_sequences
from app.model.policy import initial_policy
from tests.model.strategies import success_tensors

# A greedy planner takes the likelier first move 0 -> 2 (0.55), but from 2 the goal is hard to
# reach: the best chain is 0 -> 1 -> 3 (0.45 * 1.0).
_TRAP = np.array([
    [0.0, 0.45, 0.55, 0.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.1, 0.0, 0.3],  # from 2 the goal is hard to reach
    [0.0, 0.0, 0.0, 0.0],
])


def test_best_sequence_is_exact_not_greedy() -> None:
    success = np.ones((4, 4))
    best = best_sequences(_TRAP, success, start=0, goal=3, horizon=5, k=3)
    assert best[0].grasps == (0, 1, 3)  # 0.45 beats the greedy 0 -> 2 -> ... (0.55 * 0.3)
    assert_allclose(best[0].policy_probability, 0.45)
    assert [s.grasps for s in best[1:]] == [(0, 2, 3), (0, 2, 1, 3)]
    assert_allclose([s.policy_probability for s in best], [0.45, 0.165, 0.055])


def test_success_probability_is_product_of_p_along_chain() -> None:
    success = np.array([[1, 0.8, 0.2, 0], [0, 1, 0, 0.8], [0, 0.8, 1, 0.2], [0, 0, 0, 1.0]])
    best = best_sequences(_TRAP, success, 0, 3, horizon=5, k=1)
    assert_allclose(best[0].success_probability, 0.8 * 0.8)


def test_horizon_limits_the_number_of_moves() -> None:
    chain = np.diag(np.ones(5), k=1)  # 0 -> 1 -> ... -> 5 only
    assert best_sequences(chain, np.ones((6, 6)), 0, 5, horizon=4) == []
    assert best_sequences(chain, np.ones((6, 6)), 0, 5, horizon=5)[0].grasps == (0, 1, 2, 3, 4, 5)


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
       st.data())
def test_k_best_equals_enumeration_of_all_chains(success, horizon, k, data) -> None:
    n = success.shape[1]
    start = data.draw(st.integers(0, n - 1))
    goal = data.draw(st.integers(0, n - 1).filter(lambda g: g != start))
    weights = initial_policy(action_values(success, horizon)).q[0, :, goal, :]
    planned = best_sequences(weights, success[0], start, goal, horizon, k)
    everything = [(baseline.chain_product(weights, c), c)
                  for c in baseline.chains(n, start, goal, horizon)]
    everything = sorted(((p, len(c), c) for p, c in everything if p > 0),
                        key=lambda e: (-e[0], e[1], e[2]))
    expected = everything[:k]
    assert_allclose([s.policy_probability for s in planned], [e[0] for e in expected])
    for s in planned:
        assert s.grasps[0] == start and s.grasps[-1] == goal
        assert len(set(s.grasps)) == len(s.grasps) <= horizon + 1
        assert_allclose(s.success_probability, baseline.chain_product(success[0], s.grasps))
    # Where probabilities are distinct the chains themselves agree.
    probabilities = [e[0] for e in everything]
    if len(set(np.round(probabilities, 12))) == len(probabilities):
        assert [s.grasps for s in planned] == [e[2] for e in expected]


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
