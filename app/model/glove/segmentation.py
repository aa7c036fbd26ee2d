"""Where a glove stream holds a grasp and where it moves: two-sample tests on joint angles.

The paper models manipulation as a sequence of held grasps linked by movements (Sec. II); a data
glove sees the held grasps as stretches where the joint angles stay put up to sensor noise.
With per-joint noise sigma_j (estimated from the stream itself, robustly, from second
differences, so that smooth movement does not inflate it), the mean of n frames has variance
sigma_j^2 / n, and two windows of n_a and n_b frames of one unchanged posture give

    z = sum_j (mean_a_j - mean_b_j)^2 / (sigma_j^2 (1/n_a + 1/n_b))  ~  chi^2 with J d.o.f.

so z > J + k sqrt(2J) (k standard deviations of that chi^2) says the posture changed. The same
statistic serves twice: frame by frame, between the windows just before and just after a frame
(the hand moves there), and between the most different piece of a still stretch and the rest of
it (a slow change between two look-alike postures that no window saw; circular binary
segmentation). Times are seconds, angles radians, arrays vectorised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Second differences of white noise have variance 6 sigma^2; 1.4826 * median|x| estimates the
#: standard deviation of a normal variable.
_MAD_TO_SIGMA = 1.4826 / math.sqrt(6.0)


@dataclass(frozen=True, slots=True)
class SegmentationSettings:
    """How holds are told from movements (defaults chosen with bench/glove.py)."""

    #: Width of the windows before and after each frame that the motion test compares (s),
    #: for a stream of reference_noise at reference_rate_hz; see `motion_window`.
    window_s: float = 0.15
    reference_noise: float = math.radians(3.0)
    reference_rate_hz: float = 60.0
    #: The narrowest and widest window `motion_window` may choose (s).
    window_range_s: tuple[float, float] = (0.06, 0.25)
    #: Moving stretches are narrowed by this fraction of the window at both ends.
    margin: float = 0.5
    #: A frame moves when its z exceeds J + motion_sigmas * sqrt(2J).
    motion_sigmas: float = 4.0
    #: A split of a still stretch is a change when its z exceeds J + split_sigmas * sqrt(2J);
    #: higher than motion_sigmas because the best of many split points is tested.
    split_sigmas: float = 8.0
    #: Boundaries a still stretch may be cut at, at most (evenly spaced in longer stretches).
    most_boundaries: int = 160
    #: The shortest hold (first to last frame, s); shorter still stretches are not holds.
    min_hold_s: float = 0.3
    #: Smallest per-joint noise assumed (rad): a glove's resolution, so that a noise-free
    #: stream does not call every rounding step a movement.
    noise_floor: float = math.radians(0.5)


def change_threshold(n_joints: int, sigmas: float) -> float:
    """Given J joints and k, return J + k sqrt(2J): the chi^2_J mean plus k of its deviations."""
    return n_joints + sigmas * math.sqrt(2.0 * n_joints)


def motion_window(
    times: NDArray[np.float64], noise: NDArray[np.float64], settings: SegmentationSettings
) -> float:
    """Given frame times (F,) and the per-joint noise (J,), return the motion test's window (s).

    A movement of speed v seen through windows of width w at r frames/s gives z ~ v^2 w^3 r /
    sigma^2: the window widens as (sigma^2 / r)^(1/3) so that the same movement stays as
    detectable in a noisier or sparser stream, and narrows in a clean one, where a wide window
    would eat into short holds.
    """
    duration = times[-1] - times[0]
    rate = (len(times) - 1) / duration if duration > 0 else settings.reference_rate_hz
    rms_noise = float(np.sqrt(np.mean(noise**2)))
    ratio = (rms_noise / settings.reference_noise) ** 2 * settings.reference_rate_hz / rate
    return float(np.clip(settings.window_s * ratio ** (1.0 / 3.0), *settings.window_range_s))


def noise_scale(angles: NDArray[np.float64], floor: float) -> NDArray[np.float64]:
    """Each joint's noise sigma (J,) from angles (F, J): 1.4826 median|second difference| / sqrt(6).

    At least `floor` (and `floor` for fewer than 3 frames).
    """
    if angles.shape[0] < 3:
        return np.full(angles.shape[1], floor)
    second = angles[2:] - 2.0 * angles[1:-1] + angles[:-2]
    return np.maximum(_MAD_TO_SIGMA * np.median(np.abs(second), axis=0), floor)


def cumulative_sums(angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F + 1, J) running sums with a zero first row: frames [a, b) sum to c[b] - c[a]."""
    return np.concatenate([np.zeros((1, angles.shape[1])), np.cumsum(angles, axis=0)])


def _mean_difference_z(
    sums_a: NDArray[np.float64], n_a: NDArray[np.int64],
    sums_b: NDArray[np.float64], n_b: NDArray[np.int64], noise: NDArray[np.float64],
) -> NDArray[np.float64]:
    """z of the difference of two window means given their sums (K, J) and sizes (K,).

    0 where a window is empty.
    """
    filled = (n_a > 0) & (n_b > 0)
    safe_a, safe_b = np.maximum(n_a, 1)[:, None], np.maximum(n_b, 1)[:, None]
    difference = (sums_a / safe_a - sums_b / safe_b) / noise
    scale = 1.0 / safe_a[:, 0] + 1.0 / safe_b[:, 0]
    return np.where(filled, np.sum(difference**2, axis=1) / scale, 0.0)


def motion_statistic(
    times: NDArray[np.float64], angles: NDArray[np.float64], noise: NDArray[np.float64],
    window_s: float,
) -> NDArray[np.float64]:
    """z (F,) comparing the frames in (t - window, t] with those in (t, t + window].

    Given a stream (F,), (F, J) and noise (J,); 0 where the second window is empty.
    """
    cumulative = cumulative_sums(angles)
    frame = np.arange(len(times))
    before_start = np.searchsorted(times, times - window_s, side="right")
    after_stop = np.searchsorted(times, times + window_s, side="right")
    return _mean_difference_z(
        cumulative[frame + 1] - cumulative[before_start], frame + 1 - before_start,
        cumulative[after_stop] - cumulative[frame + 1], after_stop - frame - 1, noise)


def _runs(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(R, 2) [start, stop) of the runs of True in a 1-d mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)], axis=1)


def still_stretches(
    times: NDArray[np.float64], moving: NDArray[np.bool_], margin_s: float, min_hold_s: float
) -> NDArray[np.int64]:
    """(R, 2) [start, stop) of the stretches that hold still for at least min_hold_s.

    Given frame times (F,) and which frames move (F,); held from first to last frame, after each
    moving stretch is narrowed by margin_s at both ends (the motion test flags frames up to a window
    before a movement starts and after it ends; a stretch narrower than 2 margins vanishes).
    """
    movements = _runs(moving)
    starts = np.searchsorted(times, times[movements[:, 0]] + margin_s, side="left")
    stops = np.searchsorted(times, times[movements[:, 1] - 1] - margin_s, side="right")
    kept = stops > starts
    marks = np.zeros(len(times) + 1, dtype=np.int64)
    np.add.at(marks, starts[kept], 1)
    np.add.at(marks, stops[kept], -1)
    still = _runs(np.cumsum(marks[:-1]) == 0)
    return still[times[still[:, 1] - 1] - times[still[:, 0]] >= min_hold_s]


def _boundaries(n: int, most: int) -> NDArray[np.int64]:
    """Candidate piece boundaries of a stretch of n frames.

    Every frame index 0..n, or `most` of them evenly spaced (always 0 and n) when there are
    more.
    """
    if n + 1 <= most:
        return np.arange(n + 1)
    return np.unique(np.linspace(0, n, most).round().astype(np.int64))


def best_segment(
    times: NDArray[np.float64], angles: NDArray[np.float64], noise: NDArray[np.float64],
    min_hold_s: float, most_boundaries: int,
) -> tuple[int, int, float]:
    """The frames [i, j) of a still stretch whose mean differs most from the rest's, and that z.

    Given the stretch (n,), (n, J) and noise (J,); (0, 0, 0.0) if none fits.

    This is circular binary segmentation (Olshen et al., Biostatistics 2004): i = 0 or j = n is
    a plain split, anything else a middle piece, so a short hold between two holds of one
    look-alike grasp (A B A) is found where a single split would see no change. Every piece
    left must be at least min_hold_s long; boundaries are taken among `most_boundaries`.
    """
    n = len(times)
    edges = _boundaries(n, most_boundaries)
    first, last = np.meshgrid(edges, edges, indexing="ij")  # (K, K): piece [first, last)
    inner = last - first
    long_enough = (last > first) & (inner < n)
    long_enough &= times[np.maximum(last - 1, 0)] - times[np.minimum(first, n - 1)] >= min_hold_s
    long_enough &= (first == 0) | (times[np.maximum(first - 1, 0)] - times[0] >= min_hold_s)
    long_enough &= (last == n) | (times[-1] - times[np.minimum(last, n - 1)] >= min_hold_s)
    if not long_enough.any():
        return 0, 0, 0.0
    cumulative = cumulative_sums(angles)
    a, b = first[long_enough], last[long_enough]
    inside = cumulative[b] - cumulative[a]
    z = _mean_difference_z(inside, b - a, cumulative[n] - inside, n - (b - a), noise)
    best = int(np.argmax(z))
    return int(a[best]), int(b[best]), float(z[best])
