"""The playback timeline against a walk through its segments, and the keyframe blend."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.viewer.playback import Timeline, blend


def _walked_position(timeline: Timeline, t: float) -> float:
    """Reference: walk hold, move, hold, ... until the segment that contains t."""
    t = min(max(t, 0.0), timeline.duration)
    clock = 0.0
    for grasp in range(timeline.grasp_count):
        if t <= clock + timeline.hold or grasp == timeline.grasp_count - 1:
            return float(grasp)
        clock += timeline.hold
        if t < clock + timeline.move:
            return grasp + (t - clock) / timeline.move
        clock += timeline.move
    raise AssertionError("unreachable")


timelines = st.builds(Timeline, grasp_count=st.integers(1, 7),
                      hold=st.floats(0.0, 2.0), move=st.floats(0.05, 2.0))


@given(timelines, st.lists(st.floats(-1.0, 30.0), min_size=1, max_size=20))
def test_grasp_positions_follow_the_segments(timeline: Timeline, times: list[float]) -> None:
    expected = [_walked_position(timeline, t) for t in times]
    np.testing.assert_allclose(timeline.grasp_position(times), expected, atol=1e-9)


@given(timelines)
def test_each_grasp_is_held_from_its_start(timeline: Timeline) -> None:
    for grasp in range(timeline.grasp_count):
        start = timeline.start_of(grasp)
        held = timeline.grasp_position([start, start + timeline.hold])
        np.testing.assert_allclose(held, [grasp, grasp], atol=1e-9)
    assert timeline.grasp_position(timeline.duration) == timeline.grasp_count - 1


def test_a_three_grasp_timeline_by_hand() -> None:
    timeline = Timeline(3, hold=0.8, move=1.0)
    assert math.isclose(timeline.duration, 4.4)
    np.testing.assert_allclose(timeline.grasp_position([0.0, 0.8, 1.3, 1.8, 2.6, 3.1, 9.0]),
                               [0.0, 0.0, 0.5, 1.0, 1.0, 1.5, 2.0])
    assert timeline.start_of(2) == pytest.approx(3.6)
    assert timeline.start_of(7) == timeline.start_of(2)


@pytest.mark.parametrize("arguments", [(0,), (2, -0.1, 1.0), (2, 0.5, 0.0)])
def test_impossible_timelines_are_refused(arguments: tuple[float, ...]) -> None:
    with pytest.raises(ValueError):
        Timeline(*arguments)  # type: ignore[arg-type]


@given(st.integers(1, 6), st.integers(1, 5), st.lists(st.floats(-1.0, 7.0), max_size=10))
def test_blend_interpolates_between_neighbouring_keyframes(
    grasps: int, joints: int, positions: list[float]
) -> None:
    keyframes = np.arange(grasps * joints, dtype=float).reshape(grasps, joints) ** 1.5
    rows = blend(keyframes, positions)
    assert rows.shape == (len(positions), joints)
    for row, position in zip(rows, positions, strict=True):
        p = min(max(position, 0.0), grasps - 1)
        low, high = math.floor(p), min(math.floor(p) + 1, grasps - 1)
        expected = keyframes[low] + (p - low) * (keyframes[high] - keyframes[low])
        np.testing.assert_allclose(row, expected)
