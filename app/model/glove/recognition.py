"""Which grasps a glove stream held: template classification of its holds, with the object prior.

A hold of n frames with mean posture y (J,) is scored against every candidate posture T_g (the
Feix grasps of eq. 1 and the open hand): a subject's held posture lies around its template with
a spread tau per joint, and the mean carries the sensor noise sigma_j^2 / n, so

    log P(g | y) = -1/2 sum_j (y_j - T_gj)^2 / (tau^2 + sigma_j^2 / n) + log w_g + const

with w_g = 1, or RULED_OUT_WEIGHT for a grasp the object rules out. The paper's object influence
is binary (III-A.1); here it weighs the evidence instead of vetoing it, because a grasp the
expert thought impossible is exactly what a demonstration can teach.

Holds come from app.model.glove.segmentation: each still stretch is cut around its most different
piece while that difference is significant and the pieces classify differently; consecutive
holds of one grasp are pooled, as a demonstration collapses repeats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.glove.segmentation import (
    SegmentationSettings,
    best_segment,
    change_threshold,
    cumulative_sums,
    motion_statistic,
    motion_window,
    noise_scale,
    still_stretches,
)

#: Assumed spread tau of a subject's held posture around the stored postures, per joint: they
#: were authored by hand, not measured (seed_data/hand/postures.toml), and hands differ.
POSTURE_SPREAD = math.radians(10.0)
#: The same around the subject's own calibrated postures: what remains is how the subject
#: varies one grasp from one hold to the next.
CALIBRATED_SPREAD = math.radians(5.0)

#: Prior weight of a grasp the object rules out, against 1 for the others: it needs e^3 (about
#: 20) times the likelihood to win, strong evidence rather than none.
RULED_OUT_WEIGHT = 0.05


@dataclass(frozen=True, slots=True)
class Candidates:
    """What a hold may be: candidate postures, their log prior weights and the spread tau.

    Candidate postures (G, J) rad, their log prior weights (G,) and the spread tau (rad) of a held
    posture around its template.
    """

    templates: NDArray[np.float64]
    log_prior: NDArray[np.float64]
    spread: float


@dataclass(frozen=True, slots=True)
class HoldClassifier:
    """The candidates and the stream's per-joint noise sigma (J,)."""

    candidates: Candidates
    noise: NDArray[np.float64]

    def log_posterior(
        self, sums: NDArray[np.float64], frames: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        """log P(g | mean) (H, G), normalised over the candidates, of H holds given as angle sums.

        The sums are (H, J) over their frames (H,).
        """
        candidates = self.candidates
        means = sums / frames[:, None]
        variance = candidates.spread**2 + self.noise[None, :] ** 2 / frames[:, None]  # (H, J)
        distance = np.einsum("hgj,hj->hg", (means[:, None, :] - candidates.templates) ** 2,
                             1.0 / variance)
        score = -0.5 * distance + candidates.log_prior
        return score - np.logaddexp.reduce(score, axis=1, keepdims=True)

    def labels(self, sums: NDArray[np.float64], frames: NDArray[np.int64]) -> NDArray[np.int64]:
        """The most probable candidate (H,) of each hold."""
        return np.argmax(self.log_posterior(sums, frames), axis=1)


def log_prior(ruled_out: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Given which candidates (G,) the object rules out, return their log prior weights."""
    return np.where(ruled_out, math.log(RULED_OUT_WEIGHT), 0.0)


@dataclass(frozen=True, slots=True)
class Hold:
    """Frames [start, stop) of the stream held in one posture, with its label and posterior.

    Its candidate `label`, the posterior over the candidates (G,) and the number of frames averaged
    (holds pooled across a gap do not count the gap).
    """

    start: int
    stop: int
    label: int
    posterior: NDArray[np.float64]
    frames: int


@dataclass(frozen=True, slots=True)
class StreamHolds:
    """A stream's holds in time order, its rests and the per-joint noise (J,) estimated from it.

    Open-hand rests are left out of the holds, and repeats pooled.
    """

    holds: tuple[Hold, ...]
    rests: tuple[Hold, ...]
    noise: NDArray[np.float64]


def _sums(cumulative: NDArray[np.float64], pieces: NDArray[np.int64]) -> NDArray[np.float64]:
    """Angle sums (P, J) over frames [start, stop) of each piece (P, 2), from running sums.

    The stream's running sums are (F + 1, J).
    """
    return cumulative[pieces[:, 1]] - cumulative[pieces[:, 0]]


def piece_sums(angles: NDArray[np.float64], pieces: NDArray[np.int64]) -> NDArray[np.float64]:
    """Angle sums (P, J) over frames [start, stop) of each piece (P, 2) of a stream (F, J)."""
    return _sums(cumulative_sums(angles), pieces)


def _differ(classifier: HoldClassifier, groups: NDArray[np.int64], cumulative: NDArray[np.float64],
            parts: NDArray[np.int64]) -> bool:
    """Whether neighbouring pieces (P, 2) classify into different groups of candidates."""
    labels = groups[classifier.labels(_sums(cumulative, parts), parts[:, 1] - parts[:, 0])]
    return bool(np.any(labels[1:] != labels[:-1]))


def _split_stretch(
    times: NDArray[np.float64], angles: NDArray[np.float64], cumulative: NDArray[np.float64],
    start: int, stop: int, classifier: HoldClassifier, groups: NDArray[np.int64],
    settings: SegmentationSettings,
) -> list[tuple[int, int]]:
    """Cut frames [start, stop) recursively around their most different piece; the pieces in order.

    The cut goes on while that difference is significant and the pieces it leaves classify into
    different groups.
    """
    threshold = change_threshold(angles.shape[1], settings.split_sigmas)
    pending, pieces = [(start, stop)], []
    while pending:
        a, b = pending.pop()
        i, j, z = best_segment(times[a:b], angles[a:b], classifier.noise, settings.min_hold_s,
                               settings.most_boundaries)
        if z > threshold:
            cuts = np.unique([a, a + i, a + j, b])
            parts = np.stack([cuts[:-1], cuts[1:]], axis=1)
            if _differ(classifier, groups, cumulative, parts):
                pending += [(int(x), int(y)) for x, y in parts]
                continue
        pieces.append((a, b))
    return sorted(pieces)


def held_pieces(
    times: NDArray[np.float64], angles: NDArray[np.float64], candidates: Candidates,
    settings: SegmentationSettings, *, groups: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.int64], HoldClassifier]:
    """A stream's holds as [start, stop) pieces (P, 2), not yet pooled, and the classifier.

    Given a stream (F,) s, (F, J) rad and candidates on the same joints; the pieces are in time
    order and the classifier carries the stream's noise. A still stretch is cut where it changes
    significantly into a candidate of another group (`groups` (G,): by default each candidate is its
    own).
    """
    classifier = HoldClassifier(candidates, noise_scale(angles, settings.noise_floor))
    if groups is None:
        groups = np.arange(len(candidates.templates))
    cumulative = cumulative_sums(angles)
    window = motion_window(times, classifier.noise, settings)
    z = motion_statistic(times, angles, classifier.noise, window)
    moving = z > change_threshold(angles.shape[1], settings.motion_sigmas)
    pieces = [piece for start, stop in still_stretches(times, moving, settings.margin * window,
                                                       settings.min_hold_s)
              for piece in _split_stretch(times, angles, cumulative, int(start), int(stop),
                                          classifier, groups, settings)]
    return np.array(pieces, dtype=np.int64).reshape(-1, 2), classifier


def _run_ids(labels: NDArray[np.int64]) -> NDArray[np.int64]:
    """(P,) the number of the run of equal labels each piece belongs to."""
    return np.cumsum(np.concatenate([[0], labels[1:] != labels[:-1]])).astype(np.int64)


def _pool(
    pieces: NDArray[np.int64], labels: NDArray[np.int64], sums: NDArray[np.float64],
    runs: NDArray[np.int64], classifier: HoldClassifier,
) -> tuple[Hold, ...]:
    """Holds of the pieces, those of one run pooled: their frames averaged together."""
    if len(pieces) == 0:
        return ()
    first = np.flatnonzero(np.concatenate([[True], runs[1:] != runs[:-1]]))
    last = np.concatenate([first[1:], [len(pieces)]]) - 1
    pooled_sums = np.add.reduceat(sums, first, axis=0)
    frames = np.add.reduceat(pieces[:, 1] - pieces[:, 0], first)
    posterior = np.exp(classifier.log_posterior(pooled_sums, frames))
    return tuple(
        Hold(start=int(pieces[f, 0]), stop=int(pieces[la, 1]), label=int(labels[f]),
             posterior=posterior[k], frames=int(frames[k]))
        for k, (f, la) in enumerate(zip(first, last, strict=True)))


def rest_mask(labels: NDArray[np.int64], rest_label: int | None) -> NDArray[np.bool_]:
    """Which labels (P,) are the open hand (none if there is no rest candidate)."""
    return labels == rest_label if rest_label is not None else np.zeros(len(labels), bool)


def recognise(
    times: NDArray[np.float64], angles: NDArray[np.float64], candidates: Candidates,
    rest_label: int | None, settings: SegmentationSettings,
) -> StreamHolds:
    """A stream's holds and rests, given its candidates and the open hand's.

    Given a stream (F,) s, (F, J) rad, candidates on the same joints and the candidate that is the
    open hand (None if none is).
    """
    pieces, classifier = held_pieces(times, angles, candidates, settings)
    sums = piece_sums(angles, pieces)
    labels = classifier.labels(sums, pieces[:, 1] - pieces[:, 0])
    rest = rest_mask(labels, rest_label)
    held = ~rest
    return StreamHolds(
        # A grasp held again after a rest is pooled (the sequence collapses repeats); a rest
        # is pooled only with the rests right beside it.
        holds=_pool(pieces[held], labels[held], sums[held], _run_ids(labels[held]), classifier),
        rests=_pool(pieces[rest], labels[rest], sums[rest], _run_ids(labels)[rest], classifier),
        noise=classifier.noise)
