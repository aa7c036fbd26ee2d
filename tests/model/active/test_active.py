"""Active learning: entropy (eq. 18), normalised entropy (eq. 19) and the query ranking."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.active.entropy import entropies, rank_parent_sets
from app.model.mdp import action_values
from app.model.policy import ParentSetStatus, Policy, initial_policy
from tests.model.strategies import success_tensors


def _policy(rows: dict[tuple[int, int], list[float]], n_grasps: int = 4) -> Policy:
    q = np.zeros((1, n_grasps, n_grasps, n_grasps))
    status = np.full((1, n_grasps, n_grasps), ParentSetStatus.UNREACHABLE, dtype=np.int8)
    status[0, np.arange(n_grasps), np.arange(n_grasps)] = ParentSetStatus.TERMINAL
    for (state, goal), row in rows.items():
        q[0, state, goal] = row
        status[0, state, goal] = ParentSetStatus.DECIDED
    return Policy(q, status)


def test_eq18_entropy_hand_solved() -> None:
    policy = _policy({(0, 3): [0, 0.5, 0.25, 0.25]})
    expected = -(0.5 * math.log(0.5) + 2 * 0.25 * math.log(0.25))
    assert_allclose(entropies(policy.q).entropy[0, 0, 3], expected)


def test_eq19_uniform_distribution_has_normalised_entropy_one_whatever_its_size() -> None:
    policy = _policy({(0, 3): [0, 0.5, 0.5, 0], (1, 3): [1 / 3, 0, 1 / 3, 1 / 3]})
    values = entropies(policy.q)
    assert_allclose(values.normalized[0, 0, 3], 1.0)
    assert_allclose(values.normalized[0, 1, 3], 1.0)
    assert_array_equal(values.actions[0, [0, 1], 3], [2, 3])


def test_eq19_single_action_has_zero_normalised_entropy() -> None:
    values = entropies(_policy({(0, 3): [0, 0, 0, 1.0]}).q)
    assert values.normalized[0, 0, 3] == 0.0
    assert values.entropy[0, 0, 3] == 0.0


@settings(max_examples=40, deadline=None)
@given(success_tensors(max_grasps=5))
def test_eq18_eq19_vectorised_equals_parent_set_loop(success: np.ndarray) -> None:
    q = initial_policy(action_values(success, 3)).q
    values = entropies(q)
    for m, i, f in itertools.product(*map(range, q.shape[:3])):
        row = [x for x in q[m, i, f] if x > 0]
        h = -sum(x * math.log(x) for x in row)
        h_norm = h / math.log(len(row)) if len(row) > 1 else 0.0
        assert math.isclose(values.entropy[m, i, f], h, abs_tol=1e-12)
        assert math.isclose(values.normalized[m, i, f], h_norm, abs_tol=1e-9)
        assert 0.0 <= values.normalized[m, i, f] <= 1.0


def test_ranking_orders_by_normalised_entropy_and_skips_undecided_sets() -> None:
    policy = _policy(
        {
            (0, 3): [0, 0.9, 0.1, 0],
            (1, 3): [0.5, 0, 0.5, 0],
            (2, 3): [0, 0, 0, 1.0],
        }
    )
    ranked = rank_parent_sets(policy)
    assert len(ranked) == 3
    assert_array_equal(ranked.state, [1, 0, 2])
    assert_array_equal(ranked.goal, [3, 3, 3])
    assert np.all(np.diff(ranked.normalized_entropy) <= 0)


def test_ranking_can_be_restricted_to_one_object() -> None:
    single = _policy({(0, 3): [0, 0.5, 0.5, 0]})
    policy = Policy(np.concatenate([single.q, single.q]), np.concatenate([single.status] * 2))
    assert_array_equal(rank_parent_sets(policy, object_index=1).object_index, [1])
    assert len(rank_parent_sets(policy)) == 2


@settings(max_examples=30, deadline=None)
@given(success_tensors(), st.integers(1, 4))
def test_ranking_is_a_sorted_permutation_of_decided_sets(success, horizon) -> None:
    policy = initial_policy(action_values(success, horizon))
    ranked = rank_parent_sets(policy)
    assert len(ranked) == int(policy.decided.sum())
    assert np.all(np.diff(ranked.normalized_entropy) <= 1e-15)
    keys = set(zip(ranked.object_index, ranked.state, ranked.goal))
    assert keys == set(zip(*np.nonzero(policy.decided)))
