"""Demonstrations to observations and counts (III-B.1, paper IV)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.model.learning import (
    DemonstrationError,
    Observation,
    collapse_holds,
    count_tensor,
    novel_observations,
    observations,
)
from app.model.mdp import success_tensor


def test_each_transition_updates_its_own_parent_set_with_the_final_goal() -> None:
    assert observations([21, 23, 28], horizon=5) == [
        Observation(state=21, goal=28, action=23),
        Observation(state=23, goal=28, action=28),
    ]


def test_consecutive_repeats_collapse_into_holds() -> None:
    assert collapse_holds([1, 1, 2, 2, 2, 3, 1]) == [1, 2, 3, 1]
    assert observations([4, 4, 5, 5], horizon=5) == [Observation(4, 5, 5)]


@pytest.mark.parametrize(
    ("sequence", "message"),
    [
        ([3], "at least 2"),
        ([3, 3, 3], "at least 2"),
        ([], "at least 2"),
        ([1, 2, 3, 4, 5, 6, 7], "at most 6"),
        ([1, 2, 1], "start and end on different"),
        ([1, 3, 2, 3], "reaches its goal grasp at position 2"),
    ],
)
def test_invalid_sequences_are_rejected_with_what_is_allowed(sequence, message) -> None:
    with pytest.raises(DemonstrationError, match=message):
        observations(sequence, horizon=5)


def test_six_grasps_is_the_longest_allowed_with_horizon_five() -> None:
    assert len(observations([0, 1, 2, 3, 4, 5], horizon=5)) == 5


@given(st.lists(st.tuples(st.integers(0, 1), st.integers(0, 3), st.integers(0, 3),
                          st.integers(0, 3)), max_size=30))
def test_count_tensor_counts_every_observation(rows) -> None:
    counts = count_tensor(((m, Observation(s, g, a)) for m, s, g, a in rows), 2, 4)
    assert counts.sum() == len(rows)
    for m, s, g, a in set(rows):
        assert counts[m, s, g, a] == rows.count((m, s, g, a))


def test_novel_observations_are_those_the_expert_gives_zero() -> None:
    p = np.array([[0, 0.8, 0], [0, 0, 0.2], [0, 0, 0]])
    success = success_tensor(p, np.array([[True, True, True], [True, False, True]]))
    observed = observations([0, 1, 2], horizon=5)
    assert novel_observations(success, 0, observed) == []
    assert novel_observations(success, 1, observed) == observed
    assert novel_observations(success, 0, observations([0, 2], 5)) == [Observation(0, 2, 2)]
