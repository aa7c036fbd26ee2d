"""Recognition of held grasps: the classifier against its formula written as loops, the splitting
of still stretches against a plain recursion, and recognition of synthetic streams whose truth
is known."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from app.model.glove.recognition import (
    RULED_OUT_WEIGHT,
    Candidates,
    HoldClassifier,
    held_pieces,
    log_prior,
    recognise,
)
from app.model.glove.segmentation import (
    SegmentationSettings,
    best_segment,
    change_threshold,
    motion_statistic,
    motion_window,
    noise_scale,
    still_stretches,
)
from app.model.glove.synthesis import StreamSpec, synthetic_stream

SETTINGS = SegmentationSettings()
#: Four postures of three joints far apart (about 0.6 rad) and an open hand.
SEPARATE = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.6],
                     [0.6, 0.6, 0.6]])
OPEN = 4


def _candidates(templates: np.ndarray, ruled_out: list[int] = ()) -> Candidates:
    mask = np.zeros(len(templates), dtype=bool)
    mask[list(ruled_out)] = True
    return Candidates(templates=templates, log_prior=log_prior(mask), spread=math.radians(10))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(1, 4), st.integers(1, 4), st.integers(0, 2**32 - 1))
def test_log_posterior_is_the_gaussian_score_normalised(n_candidates, n_joints, n_holds, seed):
    rng = np.random.default_rng(seed)
    templates = rng.normal(0, 0.5, (n_candidates, n_joints))
    candidates = Candidates(templates, rng.choice([0.0, math.log(0.05)], n_candidates),
                            float(rng.uniform(0.01, 0.3)))
    noise = rng.uniform(0.005, 0.1, n_joints)
    frames = rng.integers(1, 50, n_holds)
    sums = rng.normal(0, 0.5, (n_holds, n_joints)) * frames[:, None]
    got = HoldClassifier(candidates, noise).log_posterior(sums, frames)
    for h in range(n_holds):
        scores = []
        for g in range(n_candidates):
            distance = sum((sums[h, j] / frames[h] - templates[g, j]) ** 2
                           / (candidates.spread**2 + noise[j] ** 2 / frames[h])
                           for j in range(n_joints))
            scores.append(-0.5 * distance + candidates.log_prior[g])
        total = math.log(sum(math.exp(s - max(scores)) for s in scores)) + max(scores)
        assert_allclose(got[h], [s - total for s in scores], atol=1e-9)


def test_log_prior_weighs_ruled_out_grasps_down_not_out() -> None:
    assert_allclose(log_prior(np.array([False, True])), [0.0, math.log(RULED_OUT_WEIGHT)])


def _reference_pieces(times, angles, candidates, limits):
    """held_pieces as a plain recursion over the (tested) segmentation functions."""
    noise = noise_scale(angles, limits.noise_floor)
    classifier = HoldClassifier(candidates, noise)
    window = motion_window(times, noise, limits)
    moving = motion_statistic(times, angles, noise, window) > change_threshold(
        angles.shape[1], limits.motion_sigmas)

    def label(a: int, b: int) -> int:
        return int(classifier.labels(angles[a:b].sum(axis=0)[None], np.array([b - a]))[0])

    def split(a: int, b: int) -> list[tuple[int, int]]:
        i, j, z = best_segment(times[a:b], angles[a:b], noise, limits.min_hold_s,
                               limits.most_boundaries)
        if z > change_threshold(angles.shape[1], limits.split_sigmas):
            cuts = sorted({a, a + i, a + j, b})
            parts = list(zip(cuts, cuts[1:]))
            labels = [label(x, y) for x, y in parts]
            if any(p != q for p, q in zip(labels, labels[1:])):
                return [piece for x, y in parts for piece in split(x, y)]
        return [(a, b)]

    return [piece for a, b in still_stretches(times, moving, limits.margin * window,
                                               limits.min_hold_s)
            for piece in split(int(a), int(b))]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 3), min_size=1, max_size=5), st.sampled_from([0.0, 0.01, 0.1]),
       st.sampled_from([0.03, 0.3]), st.floats(30.0, 120.0), st.integers(0, 2**32 - 1))
def test_held_pieces_equal_a_plain_recursion(labels, noise, spacing, rate, seed) -> None:
    # Postures 0.03 rad apart, moved between slowly, make still stretches that hold several.
    rng = np.random.default_rng(seed)
    templates = rng.normal(0.0, spacing, (4, 3))
    spec = StreamSpec(rate_hz=rate, dwell_s=(0.2, 1.0), transition_s=(0.05, 1.0), noise=noise,
                      drop_rate=0.1)
    stream = synthetic_stream(templates, np.array(labels), np.zeros(3), spec, rng)
    candidates = _candidates(templates)
    pieces, _ = held_pieces(stream.times, stream.angles, candidates, SETTINGS)
    assert pieces.tolist() == [list(p) for p in _reference_pieces(
        stream.times, stream.angles, candidates, SETTINGS)]


def _stream(labels, noise=0.0, seed=0, **spec):
    rng = np.random.default_rng(seed)
    return synthetic_stream(SEPARATE, np.array(labels), np.zeros(3),
                            StreamSpec(noise=noise, **spec), rng)


def test_a_clean_stream_gives_its_grasps_in_their_dwells_and_rests_apart() -> None:
    stream = _stream([OPEN, 0, 2, 1, OPEN], rate_hz=60.0)
    found = recognise(stream.times, stream.angles, _candidates(SEPARATE), OPEN, SETTINGS)
    assert [h.label for h in found.holds] == [0, 2, 1]
    assert [r.label for r in found.rests] == [OPEN, OPEN]
    assert found.rests[0].stop <= found.holds[0].start
    assert found.holds[-1].stop <= found.rests[1].start
    for k, hold in enumerate(found.holds, start=1):
        # Within the movements around its dwell (a movement's slow end may count as held)...
        assert stream.dwells[k - 1, 1] < stream.times[hold.start]
        assert stream.times[hold.stop - 1] < stream.dwells[k + 1, 0]
        # ...and covering most of the dwell.
        start, end = stream.dwells[k]
        covered = min(end, stream.times[hold.stop - 1]) - max(start, stream.times[hold.start])
        assert covered >= 0.8 * (end - start)
        assert hold.posterior[hold.label] > 0.99
        assert hold.posterior.sum() == pytest.approx(1.0)


def test_a_noisy_sparse_stream_with_dropped_frames_still_gives_its_grasps() -> None:
    stream = _stream([0, 3, 1, 2], noise=math.radians(5), seed=3, rate_hz=30.0,
                     drop_rate=0.2)
    found = recognise(stream.times, stream.angles, _candidates(SEPARATE), OPEN, SETTINGS)
    assert [h.label for h in found.holds] == [0, 3, 1, 2]


def test_repeats_are_pooled_across_a_rest_like_a_demonstration_collapses_them() -> None:
    stream = _stream([1, OPEN, 1, 2], rate_hz=50.0, dwell_s=(1.0, 1.0))
    found = recognise(stream.times, stream.angles, _candidates(SEPARATE), OPEN, SETTINGS)
    assert [h.label for h in found.holds] == [1, 2]
    pooled = found.holds[0]
    assert pooled.frames < pooled.stop - pooled.start  # the rest between is not averaged
    assert stream.times[pooled.start] < stream.dwells[1, 0] < stream.times[pooled.stop - 1]


def test_look_alike_grasps_in_a_row_are_told_apart_without_a_visible_movement() -> None:
    # B differs from A by 0.05 rad on one joint: a slow move no motion window sees at this noise.
    look_alike = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [1.0, 1.0, 1.0]])
    rng = np.random.default_rng(4)
    spec = StreamSpec(rate_hz=100.0, dwell_s=(1.0, 1.0), transition_s=(1.0, 1.0),
                      noise=math.radians(1.0))
    stream = synthetic_stream(look_alike, np.array([0, 1, 0]), np.zeros(3), spec, rng)
    candidates = Candidates(look_alike, np.zeros(3), math.radians(1.0))
    found = recognise(stream.times, stream.angles, candidates, None, SETTINGS)
    assert [h.label for h in found.holds] == [0, 1, 0]


def test_a_staircase_of_look_alikes_is_cut_into_each_of_its_steps() -> None:
    steps = np.array([[0.0, 0.0], [0.04, 0.0], [0.08, 0.0], [0.12, 0.0]])
    rng = np.random.default_rng(5)
    spec = StreamSpec(rate_hz=100.0, dwell_s=(0.8, 0.8), transition_s=(0.8, 0.8),
                      noise=math.radians(0.5))
    stream = synthetic_stream(steps, np.arange(4), np.zeros(2), spec, rng)
    candidates = Candidates(steps, np.zeros(4), math.radians(1.0))
    found = recognise(stream.times, stream.angles, candidates, None, SETTINGS)
    assert [h.label for h in found.holds] == [0, 1, 2, 3]


def test_the_object_prior_tips_a_doubtful_hold_but_strong_evidence_wins() -> None:
    times = np.arange(100) / 50.0
    between = np.tile((SEPARATE[1] + SEPARATE[2]) / 2, (100, 1))  # as near 1 as 2
    neutral = recognise(times, between, _candidates(SEPARATE), None, SETTINGS).holds[0]
    assert neutral.posterior[1] == pytest.approx(neutral.posterior[2])
    tipped = recognise(times, between, _candidates(SEPARATE, [1]), None, SETTINGS).holds[0]
    assert tipped.label == 2
    assert tipped.posterior[2] / tipped.posterior[1] == pytest.approx(1 / RULED_OUT_WEIGHT)
    at_one = np.tile(SEPARATE[1], (100, 1))
    novel = recognise(times, at_one, _candidates(SEPARATE, [1]), None, SETTINGS).holds[0]
    assert novel.label == 1


def test_a_stream_that_never_holds_still_has_no_holds() -> None:
    times = np.arange(200) / 100.0
    sweep = np.outer(times, [0.5, -0.5, 0.3])
    found = recognise(times, sweep, _candidates(SEPARATE), OPEN, SETTINGS)
    assert found.holds == () and found.rests == ()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 4), min_size=1, max_size=4), st.floats(-100.0, 100.0),
       st.permutations(range(3)), st.integers(0, 2**32 - 1))
def test_recognition_ignores_the_clock_origin_and_the_joint_order(labels, shift, order, seed):
    stream = _stream(labels, noise=0.02, seed=seed, rate_hz=60.0, drop_rate=0.05)
    candidates = _candidates(SEPARATE)
    found = recognise(stream.times, stream.angles, candidates, OPEN, SETTINGS)
    shifted = recognise(stream.times + shift, stream.angles, candidates, OPEN, SETTINGS)
    order = list(order)
    permuted = recognise(stream.times, stream.angles[:, order],
                         Candidates(SEPARATE[:, order], candidates.log_prior, candidates.spread),
                         OPEN, SETTINGS)
    for other in (shifted, permuted):
        assert [(h.start, h.stop, h.label) for h in other.holds] == [
            (h.start, h.stop, h.label) for h in found.holds]
