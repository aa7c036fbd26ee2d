"""Per-subject templates: measured grasps as measured, the rest moved by the subject's mean
offset; calibration holds found in order in a synthetic calibration stream."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model.glove.calibration import calibration_holds, subject_templates
from app.model.glove.recognition import Candidates
from app.model.glove.segmentation import SegmentationSettings
from app.model.glove.synthesis import StreamSpec, synthetic_stream


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(1, 4), st.integers(0, 2**32 - 1))
def test_subject_templates_follow_their_definition(n_grasps, n_joints, seed) -> None:
    rng = np.random.default_rng(seed)
    stored = rng.normal(0, 0.5, (n_grasps, n_joints))
    measured = np.where(rng.random((n_grasps, n_joints)) < 0.5, np.nan,
                        rng.normal(0, 0.5, (n_grasps, n_joints)))
    got = subject_templates(stored, measured)
    for j in range(n_joints):
        differences = [measured[g, j] - stored[g, j] for g in range(n_grasps)
                       if not math.isnan(measured[g, j])]
        offset = sum(differences) / len(differences) if differences else 0.0
        for g in range(n_grasps):
            expected = stored[g, j] + offset if math.isnan(measured[g, j]) else measured[g, j]
            assert got[g, j] == expected or math.isclose(got[g, j], expected, abs_tol=1e-12)


def test_a_glove_offset_measured_on_two_grasps_moves_every_template() -> None:
    stored = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    offset = np.array([0.1, -0.05])
    measured = np.full_like(stored, np.nan)
    measured[[0, 2]] = stored[[0, 2]] + offset
    assert_allclose(subject_templates(stored, measured), stored + offset)


def test_calibration_holds_come_in_order_without_the_rests_between_them() -> None:
    templates = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.0, 0.6, 0.0], [0.6, 0.6, 0.6]])
    offset = np.array([0.05, -0.03, 0.02])
    rng = np.random.default_rng(0)
    held = np.array([3, 0, 3, 1, 3, 2, 3])  # open, grasp, open, grasp...: a typical protocol
    stream = synthetic_stream(templates, held, offset,
                              StreamSpec(rate_hz=60.0, noise=math.radians(1.0)), rng)
    candidates = Candidates(templates, np.zeros(4), math.radians(10.0))
    pieces, means = calibration_holds(stream.times, stream.angles, candidates, 3,
                                      SegmentationSettings())
    assert len(pieces) == 3
    assert_allclose(means, templates[:3] + offset, atol=math.radians(1.0))
    assert np.all(np.diff(pieces[:, 0]) > 0)


def test_calibration_cuts_holds_at_the_open_hand_not_between_look_alike_grasps() -> None:
    # 0 and 1 differ by 0.05 rad on one joint, moved between slowly: only the open hand cuts.
    templates = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.6, 0.6, 0.6]])
    spec = StreamSpec(rate_hz=100.0, dwell_s=(1.0, 1.0), transition_s=(1.0, 1.0),
                      noise=math.radians(1.0))
    candidates = Candidates(templates, np.zeros(3), math.radians(1.0))
    for held, expected in (([2, 0, 1, 2], 1), ([2, 0, 2, 1, 2], 2)):
        stream = synthetic_stream(templates, np.array(held), np.zeros(3), spec,
                                  np.random.default_rng(1))
        pieces, _ = calibration_holds(stream.times, stream.angles, candidates, 2,
                                      SegmentationSettings())
        assert len(pieces) == expected
