"""Fig. 8 histograms and Fig. 9 changed plans on hand-made policies."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model.active.progress import (
    ChangedPlan,
    changed_best_plans,
    changed_parent_sets,
    entropy_histograms,
    ranked_by_shift,
)
from app.model.planning.table import PlannedSequence


def test_histograms_count_parent_sets_and_changes() -> None:
    initial = np.array([0.0, 0.15, 0.5, 0.95, 1.0])
    learned = np.array([0.3, 0.15, 0.45, 0.9, 1.0])
    h = entropy_histograms(initial, learned, bins=4)
    assert_allclose(h.edges, [0.0, 0.25, 0.5, 0.75, 1.0])
    assert_array_equal(h.initial, [2, 0, 1, 2])  # 1.0 falls in the last, closed bin
    assert_array_equal(h.learned, [1, 2, 0, 2])
    # Delta = initial - learned: -0.3 (entropy rose), 0.05, 0.05; the limit is the nice 0.5.
    assert_allclose(h.difference_edges, [-0.5, -0.25, 0.0, 0.25, 0.5])
    assert_array_equal(h.difference, [1, 0, 2, 0])
    assert (h.parent_sets, h.changed, h.increased) == (5, 3, 1)


def test_histograms_without_learning_have_no_difference() -> None:
    values = np.array([0.2, 0.7])
    h = entropy_histograms(values, values.copy(), bins=2)
    assert h.changed == 0 and h.difference.sum() == 0
    assert_allclose(h.difference_edges, [-1.0, 0.0, 1.0])


@pytest.mark.parametrize("bad", [(np.zeros(2), np.zeros(3)), (np.zeros((2, 2)), np.zeros((2, 2)))])
def test_histograms_need_matching_vectors(bad: tuple[np.ndarray, np.ndarray]) -> None:
    with pytest.raises(ValueError):
        entropy_histograms(*bad)


def _policy(rows: dict[tuple[int, int], dict[int, float]], n: int = 4) -> np.ndarray:
    """q (N, N, N) with q[state, goal, action] given per (state, goal)."""
    q = np.zeros((n, n, n))
    for (state, goal), actions in rows.items():
        for action, value in actions.items():
            q[state, goal, action] = value
    return q


def test_only_pairs_whose_best_chain_moved_are_reported() -> None:
    success = np.full((4, 4), 0.8)
    # Goal 3: from 0 the prior prefers 0 -> 1 -> 3; learning makes 0 -> 2 -> 3 the best.
    rows = {(0, 3): {1: 0.6, 2: 0.4}, (1, 3): {3: 1.0}, (2, 3): {3: 1.0}}
    initial = _policy(rows)
    learned = _policy({**rows, (0, 3): {1: 0.3, 2: 0.7}})
    changed = changed_best_plans(initial, learned, success, horizon=3)
    assert [(c.start, c.goal) for c in changed] == [(0, 3)]
    assert changed[0].initial.grasps == (0, 1, 3) and changed[0].learned.grasps == (0, 2, 3)
    assert changed_best_plans(initial, initial.copy(), success, horizon=3) == []


def test_a_changed_success_changes_plans_even_where_q_stays() -> None:
    success = np.full((4, 4), 0.8)
    rows = {(0, 3): {1: 0.5, 2: 0.5}, (1, 3): {3: 1.0}, (2, 3): {3: 1.0}}
    q = _policy(rows)
    # Equally probable moves: the surer completion decides (II-D); an override making 1 -> 3
    # complex turns the generated 0 -> 1 -> 3 into 0 -> 2 -> 3 with the same q.
    surer_via_two = success.copy()
    surer_via_two[1, 3] = 0.2
    assert changed_best_plans(q, q.copy(), success, horizon=3) == []
    changed = changed_best_plans(q, q.copy(), success, horizon=3, learned_success=surer_via_two)
    assert [(c.start, c.goal, c.initial.grasps, c.learned.grasps) for c in changed] == [
        (0, 3, (0, 1, 3), (0, 2, 3))]


policies = arrays(np.float64, (3, 3, 3), elements=st.sampled_from([0.0, 0.25, 0.5, 1.0]))


@settings(max_examples=50, deadline=None)
@given(before=policies, after=policies)
def test_changed_parent_sets_agree_with_a_loop(before, after) -> None:
    expected = []
    for state in range(3):
        for goal in range(3):
            shift = max(abs(after[state, goal, a] - before[state, goal, a]) for a in range(3))
            if shift > 1e-9:
                best = [int(np.argmax(q[state, goal])) if q[state, goal].max() > 0 else -1
                        for q in (before, after)]
                expected.append((-shift, goal, state, shift, *best))
    expected.sort()
    found = changed_parent_sets(before, after)
    assert [(int(s), int(g), float(d), int(a), int(b)) for s, g, d, a, b in zip(
        found.state, found.goal, found.shift, found.action_before, found.action_after,
        strict=True)] == [(s, g, d, a, b) for _, g, s, d, a, b in expected]


def test_ranking_puts_the_largest_shift_first() -> None:
    def plan(p: float | None) -> PlannedSequence | None:
        return None if p is None else PlannedSequence((0, 1), p, 0.8, 1.0)
    small = ChangedPlan(0, 1, plan(0.5), plan(0.6))
    large = ChangedPlan(2, 1, plan(0.1), plan(0.6))
    appeared = ChangedPlan(3, 1, plan(None), plan(0.2))
    assert ranked_by_shift([small, large, appeared]) == [appeared, large, small]
