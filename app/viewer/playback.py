"""The timing of a played grasp sequence: hold each grasp, then move to the next.

The paper (Sec. IV) executes a sequence by interpolating joint angles from one grasp to the
next. An operator has to see each grasp, so playback holds grasp k for `hold` seconds and then
moves linearly in joint space to grasp k + 1 in `move` seconds:

    [hold g0][move g0 -> g1][hold g1] ... [move g(n-2) -> g(n-1)][hold g(n-1)]

A point of the timeline is a *grasp position* p in [0, n - 1]: p = k while grasp k is held,
k + f (0 < f < 1) a fraction f of the way from grasp k to grasp k + 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Seconds a grasp is held before the hand moves on (the issue asks for about 0.8 s).
DEFAULT_HOLD = 0.8
#: Seconds of the joint-space move from one grasp to the next.
DEFAULT_MOVE = 1.0
#: The slowest and the fastest playback speed factor an operator may choose.
SPEEDS = (0.25, 4.0)


@dataclass(frozen=True, slots=True)
class Timeline:
    """The playback timeline of a sequence of `grasp_count` grasps."""

    grasp_count: int
    hold: float = DEFAULT_HOLD
    move: float = DEFAULT_MOVE

    def __post_init__(self) -> None:
        if self.grasp_count < 1:
            raise ValueError(f"a timeline needs at least one grasp, got {self.grasp_count}")
        if self.hold < 0 or self.move <= 0:
            raise ValueError(f"hold must be >= 0 and move > 0 (got {self.hold}, {self.move})")

    @property
    def duration(self) -> float:
        """Seconds from the start of the first hold to the end of the last."""
        return self.grasp_count * self.hold + (self.grasp_count - 1) * self.move

    def grasp_position(self, seconds: ArrayLike) -> NDArray[np.float64]:
        """Given times (s, any shape; clipped to [0, duration]), return their grasp positions."""
        t = np.clip(np.asarray(seconds, dtype=float), 0.0, self.duration)
        period = self.hold + self.move
        grasp = np.minimum(np.floor(t / period), self.grasp_count - 1)
        into_move = t - grasp * period - self.hold
        position = grasp + np.clip(into_move / self.move, 0.0, 1.0)
        # The end is the last grasp exactly, whatever the rounding of t / period.
        return np.where(t >= self.duration, float(self.grasp_count - 1), position)

    def start_of(self, grasp_index: int) -> float:
        """Given a grasp index 0..n-1, return the time (s) its hold begins."""
        index = min(max(grasp_index, 0), self.grasp_count - 1)
        return index * (self.hold + self.move)


def blend(keyframes: NDArray[np.float64], positions: ArrayLike) -> NDArray[np.float64]:
    """Given keyframes (n, J) and grasp positions (...,), return the blended rows (..., J).

    A keyframe row holds the joint angles of one grasp; the blend is linear: row k at p = k, mixed
    between k and k+1."""
    rows = np.asarray(keyframes, dtype=float)
    p = np.clip(np.asarray(positions, dtype=float), 0.0, len(rows) - 1)
    low = np.floor(p).astype(int)
    high = np.minimum(low + 1, len(rows) - 1)
    fraction = (p - low)[..., None]
    return rows[low] + fraction * (rows[high] - rows[low])
