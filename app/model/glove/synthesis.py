"""Synthetic data-glove streams made from postures.

The ground truth of the recognition benchmark (bench/glove.py) and tests.

A subject holds each posture of a sequence for a dwell, then moves to the next one in joint
space along a minimum-jerk path (the paper's robot interpolates joint angles from grasp to grasp,
Sec. IV; minimum jerk, x(u) = 10u^3 - 15u^4 + 6u^5, gives the bell-shaped speed of human
movements). The glove adds the subject's constant per-joint offset (how the glove sits on this
hand) and independent Gaussian noise per joint and frame, samples at a fixed rate and loses
frames at random.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class StreamSpec:
    """How a synthetic stream is recorded: seconds, Hz and radians."""

    rate_hz: float = 60.0
    dwell_s: tuple[float, float] = (0.5, 2.0)
    transition_s: tuple[float, float] = (0.3, 1.0)
    #: Standard deviation of each joint's noise in each frame (rad).
    noise: float = 0.0
    #: Fraction of frames lost (each independently).
    drop_rate: float = 0.0


@dataclass(frozen=True, slots=True)
class SyntheticStream:
    """Frame times (F,) s, angles (F, J) rad, the held labels (K,) and each dwell's span.

    Each dwell's [start, end] (K, 2) is in seconds.
    """

    times: NDArray[np.float64]
    angles: NDArray[np.float64]
    labels: NDArray[np.int64]
    dwells: NDArray[np.float64]


def minimum_jerk(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Given phases u in [0, 1], return the minimum-jerk position 10u^3 - 15u^4 + 6u^5."""
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def synthetic_stream(
    templates: NDArray[np.float64], labels: NDArray[np.int64], offset: NDArray[np.float64],
    spec: StreamSpec, rng: np.random.Generator,
) -> SyntheticStream:
    """A stream recorded as `spec` says, holding the labels in order (at least two frames).

    Given postures (G, J), the labels to hold in order (K,) and the subject's offset (J,).
    """
    labels = np.asarray(labels, dtype=np.int64)
    dwell = rng.uniform(*spec.dwell_s, size=len(labels))
    moves = rng.uniform(*spec.transition_s, size=len(labels) - 1)
    # Alternating dwell and movement durations; boundaries[2k] starts dwell k.
    durations = np.empty(2 * len(labels) - 1)
    durations[0::2], durations[1::2] = dwell, moves
    boundaries = np.concatenate([[0.0], np.cumsum(durations)])
    times = np.arange(0.0, boundaries[-1], 1.0 / spec.rate_hz)
    kept = rng.random(len(times)) >= spec.drop_rate
    kept[[0, -1]] = True
    times = times[kept]
    phase = np.clip(np.searchsorted(boundaries, times, side="right") - 1, 0, len(durations) - 1)
    origin = labels[phase // 2]
    target = labels[(phase + 1) // 2]
    progress = np.where(phase % 2 == 1,
                        (times - boundaries[phase]) / durations[phase], 0.0)
    path = minimum_jerk(np.clip(progress, 0.0, 1.0))[:, None]
    clean = templates[origin] + path * (templates[target] - templates[origin])
    noise = rng.normal(0.0, spec.noise, size=clean.shape) if spec.noise > 0 else 0.0
    dwells = np.stack([boundaries[0::2], boundaries[1::2]], axis=1)
    return SyntheticStream(times=times, angles=clean + offset + noise, labels=labels,
                           dwells=dwells)
