"""Segmentation of a glove stream: each vectorised test against a loop that follows its
definition, on small random streams, and the statistics' behaviour on known signals."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model.glove.segmentation import (
    SegmentationSettings,
    best_segment,
    change_threshold,
    motion_statistic,
    motion_window,
    noise_scale,
    still_stretches,
)


@st.composite
def streams(draw: st.DrawFn, max_frames: int = 40, max_joints: int = 3):
    """Irregular frame times (F,) and piecewise-constant angles with noise (F, J)."""
    n_frames = draw(st.integers(2, max_frames))
    n_joints = draw(st.integers(1, max_joints))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    times = np.cumsum(rng.uniform(0.005, 0.05, n_frames)) + draw(st.floats(-5.0, 5.0))
    levels = rng.normal(0.0, 0.5, (draw(st.integers(1, 4)), n_joints))
    which = np.sort(rng.integers(0, len(levels), n_frames))
    angles = levels[which] + rng.normal(0.0, draw(st.sampled_from([0.0, 0.01, 0.1])),
                                        (n_frames, n_joints))
    return times, angles


def _z(a: list[np.ndarray], b: list[np.ndarray], noise: np.ndarray) -> float:
    """The two-sample statistic of the module docstring, written out."""
    mean_a, mean_b = sum(a) / len(a), sum(b) / len(b)
    return float(sum(((mean_a[j] - mean_b[j]) / noise[j]) ** 2 for j in range(len(noise)))
                 / (1 / len(a) + 1 / len(b)))


@settings(max_examples=60, deadline=None)
@given(streams(), st.floats(0.0, 0.05))
def test_noise_scale_is_the_median_of_second_differences(stream, floor) -> None:
    _, angles = stream
    expected = []
    for j in range(angles.shape[1]):
        column = list(angles[:, j])
        second = [abs(column[k + 1] - 2 * column[k] + column[k - 1])
                  for k in range(1, len(column) - 1)]
        sigma = 1.4826 * statistics.median(second) / math.sqrt(6) if second else 0.0
        expected.append(max(sigma, floor))
    assert_allclose(noise_scale(angles, floor), expected, rtol=1e-12, atol=1e-15)


def test_noise_scale_estimates_white_noise_despite_a_movement() -> None:
    rng = np.random.default_rng(1)
    ramp = np.linspace(0.0, 2.0, 3000)[:, None] * np.ones((1, 2))
    noisy = ramp + rng.normal(0.0, 0.03, ramp.shape)
    assert_allclose(noise_scale(noisy, 1e-6), [0.03, 0.03], rtol=0.1)


@settings(max_examples=60, deadline=None)
@given(streams(), st.floats(0.01, 0.3))
def test_motion_statistic_compares_the_windows_before_and_after_each_frame(stream, window):
    times, angles = stream
    noise = noise_scale(angles, 0.01)
    expected = []
    for t in times:
        before = [angles[i] for i in range(len(times)) if t - window < times[i] <= t]
        after = [angles[i] for i in range(len(times)) if t < times[i] <= t + window]
        expected.append(_z(before, after, noise) if after else 0.0)
    assert_allclose(motion_statistic(times, angles, noise, window), expected,
                    rtol=1e-9, atol=1e-9)


def test_motion_statistic_of_pure_noise_is_chi_squared_and_a_step_stands_out() -> None:
    rng = np.random.default_rng(2)
    times = np.arange(2000) / 100.0
    angles = rng.normal(0.0, 0.02, (2000, 10))
    still = motion_statistic(times, angles, np.full(10, 0.02), 0.1)
    assert abs(np.mean(still[:-10]) - 10) < 1.0  # chi^2 with J = 10 degrees of freedom
    assert np.mean(still > change_threshold(10, 4.0)) < 0.01  # rare, brief false alarms
    angles[1000:, 0] += 0.2  # ten noise deviations on one joint
    z = motion_statistic(times, angles, np.full(10, 0.02), 0.1)
    assert np.argmax(z) == 999
    assert z[999] > 5 * np.max(still)


@settings(max_examples=60, deadline=None)
@given(streams(), st.floats(0.0, 0.1), st.floats(0.0, 0.3), st.data())
def test_still_stretches_follow_their_definition(stream, margin, min_hold, data) -> None:
    times, _ = stream
    moving = np.array(data.draw(st.lists(st.booleans(), min_size=len(times),
                                         max_size=len(times))))
    narrowed = [False] * len(times)
    k = 0
    while k < len(times):
        if not moving[k]:
            k += 1
            continue
        end = k
        while end + 1 < len(times) and moving[end + 1]:
            end += 1
        for i in range(k, end + 1):
            if times[k] + margin <= times[i] <= times[end] - margin:
                narrowed[i] = True
        k = end + 1
    expected, k = [], 0
    while k < len(times):
        if narrowed[k]:
            k += 1
            continue
        end = k
        while end + 1 < len(times) and not narrowed[end + 1]:
            end += 1
        if times[end] - times[k] >= min_hold:
            expected.append([k, end + 1])
        k = end + 1
    found = still_stretches(times, moving, margin, min_hold)
    assert found.tolist() == expected


@settings(max_examples=60, deadline=None)
@given(streams(max_frames=24), st.floats(0.0, 0.2))
def test_best_segment_is_the_most_different_piece(stream, min_hold) -> None:
    times, angles = stream
    noise = noise_scale(angles, 0.01)
    n = len(times)

    def allowed(i: int, j: int) -> bool:
        pieces = [(a, b) for a, b in ((0, i), (i, j), (j, n)) if b > a]
        return (len(pieces) > 1 and i < j
                and all(times[b - 1] - times[a] >= min_hold for a, b in pieces))

    candidates = {(i, j): _z([angles[k] for k in range(i, j)],
                             [angles[k] for k in range(n) if not i <= k < j], noise)
                  for i in range(n + 1) for j in range(n + 1) if allowed(i, j)}
    i, j, z = best_segment(times, angles, noise, min_hold, most_boundaries=n + 1)
    if not candidates:
        assert (i, j, z) == (0, 0, 0.0)
        return
    best = max(candidates.values())
    assert z == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert candidates[i, j] == pytest.approx(best, rel=1e-9, abs=1e-9)


def test_best_segment_finds_a_short_middle_hold_a_single_split_misses() -> None:
    times = np.arange(300) / 100.0
    angles = np.zeros((300, 2))
    angles[130:180] = [0.05, 0.0]  # A B A: B in the middle, 0.5 s
    noise = np.full(2, 0.01)
    i, j, z = best_segment(times, angles, noise, 0.3, most_boundaries=301)
    assert (i, j) == (130, 180) and z > change_threshold(2, 8.0)
    coarse = best_segment(times, angles, noise, 0.3, most_boundaries=60)
    assert abs(coarse[0] - 130) <= 3 and abs(coarse[1] - 180) <= 3


def test_motion_window_widens_with_noise_and_narrows_with_rate() -> None:
    limits = SegmentationSettings()
    times = np.arange(601) / 60.0
    reference = motion_window(times, np.full(5, limits.reference_noise), limits)
    assert reference == pytest.approx(limits.window_s)
    twice = motion_window(times, np.full(5, 1.3 * limits.reference_noise), limits)
    assert twice == pytest.approx(limits.window_s * 1.3 ** (2 / 3))
    faster = motion_window(np.arange(1201) / 120.0, np.full(5, limits.reference_noise), limits)
    assert faster == pytest.approx(limits.window_s * 0.5 ** (1 / 3))
    assert motion_window(times, np.full(5, 1e-6), limits) == limits.window_range_s[0]
    assert motion_window(times, np.full(5, 1.0), limits) == limits.window_range_s[1]
