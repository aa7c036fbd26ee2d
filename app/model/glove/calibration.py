"""A subject's own postures from a calibration stream, and the templates recognition uses.

In the stream the subject holds given grasps in a given order; the templates are those recognition
uses for that subject.

A glove sits differently on every hand, so a subject's held postures differ from the stored
ones by a roughly constant offset per joint plus the subject's own way of forming each grasp.
A measured grasp is its own template; a grasp not measured gets the stored posture moved by the
subject's mean offset (over the grasps measured on that joint), so that one calibration of a
few grasps already corrects the glove's fit for all of them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from app.model.glove.recognition import Candidates, held_pieces, piece_sums, rest_mask
from app.model.glove.segmentation import SegmentationSettings


def calibration_holds(
    times: NDArray[np.float64], angles: NDArray[np.float64], candidates: Candidates,
    rest_label: int | None, settings: SegmentationSettings,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """A calibration stream's holds other than open-hand rests, with their mean postures.

    Given the stream (F,) s, (F, J) rad and the default candidates, return the holds as [start,
    stop) frames (H, 2) and their mean postures (H, J), in time order. The candidates only tell a
    grasp from the open hand: they are what the calibration corrects, so they do not judge where one
    grasp ends and the next begins (two of this subject's grasps may look alike to them).
    """
    groups = rest_mask(np.arange(len(candidates.templates)), rest_label).astype(np.int64)
    pieces, classifier = held_pieces(times, angles, candidates, settings, groups=groups)
    sums = piece_sums(angles, pieces)
    frames = pieces[:, 1] - pieces[:, 0]
    held = ~rest_mask(classifier.labels(sums, frames), rest_label)
    return pieces[held], sums[held] / frames[held, None]


def subject_templates(
    stored: NDArray[np.float64], measured: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The subject's templates (G, J): measured where measured, elsewhere stored plus an offset.

    Given the stored postures (G, J) and the subject's measured ones (G, J; NaN where not measured);
    the offset is the joint's mean (measured - stored) over the grasps measured on it (0 if none).
    """
    difference = measured - stored
    counts = np.sum(~np.isnan(difference), axis=0)
    offset = np.where(counts > 0, np.nansum(difference, axis=0) / np.maximum(counts, 1), 0.0)
    return np.where(np.isnan(measured), stored + offset, measured)
