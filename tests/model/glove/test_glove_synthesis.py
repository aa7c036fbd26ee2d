"""Synthetic glove streams: the benchmark's ground truth is what it says it is."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model.glove.synthesis import StreamSpec, minimum_jerk, synthetic_stream


def test_minimum_jerk_starts_and_ends_at_rest() -> None:
    u = np.linspace(0.0, 1.0, 1001)
    x = minimum_jerk(u)
    assert_allclose(x[[0, 500, -1]], [0.0, 0.5, 1.0])
    assert np.all(np.diff(x) >= 0)
    speed = np.gradient(x, u)
    assert speed[0] < 1e-2 and speed[-1] < 1e-2 and speed[500] == max(speed)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 2), min_size=1, max_size=5), st.floats(30.0, 120.0),
       st.floats(0.0, 0.5), st.integers(0, 2**32 - 1))
def test_a_stream_holds_each_posture_through_its_dwell(labels, rate, drop_rate, seed) -> None:
    templates = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, -1.0]])
    offset = np.array([0.1, 0.2])
    spec = StreamSpec(rate_hz=rate, drop_rate=drop_rate)
    stream = synthetic_stream(templates, np.array(labels), offset, spec,
                              np.random.default_rng(seed))
    assert np.all(np.diff(stream.times) > 0) and len(stream.times) >= 2
    assert np.all(np.diff(stream.times) >= 1 / rate - 1e-9)
    durations = stream.dwells[:, 1] - stream.dwells[:, 0]
    assert np.all((durations >= 0.5) & (durations <= 2.0))
    moves = stream.dwells[1:, 0] - stream.dwells[:-1, 1]
    assert np.all((moves >= 0.3) & (moves <= 1.0))
    for label, (start, end) in zip(labels, stream.dwells, strict=True):
        inside = (stream.times >= start) & (stream.times < end)
        assert_allclose(stream.angles[inside], np.tile(templates[label] + offset,
                                                       (inside.sum(), 1)))


def test_noise_and_dropped_frames_are_as_specified() -> None:
    spec = StreamSpec(rate_hz=100.0, dwell_s=(50.0, 50.0), noise=0.02, drop_rate=0.25)
    stream = synthetic_stream(np.zeros((1, 3)), np.array([0]), np.zeros(3), spec,
                              np.random.default_rng(1))
    assert abs(len(stream.times) / 5000 - 0.75) < 0.03
    assert_allclose(stream.angles.std(axis=0), 0.02, rtol=0.05)
