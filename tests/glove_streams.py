"""Glove streams for the tests: the stored postures held in a sequence, as JSON or CSV."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from app.model.glove.synthesis import StreamSpec, SyntheticStream, synthetic_stream
from app.services.glove.recognition import OPEN_HAND, stored_templates
from app.viewer.postures import GRASP_IDS, JOINT_NAMES


def posture_stream(
    grasps: Sequence[int], *, noise_deg: float = 3.0, rate_hz: float = 60.0, seed: int = 0,
    offset: np.ndarray | None = None, rests: bool = True, open_between: bool = False,
) -> SyntheticStream:
    """A stream over all the model's joints holding `grasps` (ids) in order, with the open
    hand before and after (`rests`) and between them (`open_between`, as in a calibration),
    Gaussian noise, 5 % of frames dropped."""
    labels = [GRASP_IDS.index(g) for g in grasps]
    if open_between:
        labels = [label for g in labels for label in (g, OPEN_HAND)][:-1]
    if rests:
        labels = [OPEN_HAND, *labels, OPEN_HAND]
    spec = StreamSpec(rate_hz=rate_hz, noise=math.radians(noise_deg), drop_rate=0.05)
    return synthetic_stream(stored_templates(JOINT_NAMES), np.array(labels),
                            np.zeros(len(JOINT_NAMES)) if offset is None else offset, spec,
                            np.random.default_rng(seed))


def json_body(stream: SyntheticStream, **fields: Any) -> dict[str, Any]:
    """The stream as the JSON body of POST /recognitions, with other fields."""
    frames = [{"t": float(t), "q": [float(a) for a in q]}
              for t, q in zip(stream.times, stream.angles, strict=True)]
    return {"joints": list(JOINT_NAMES), "frames": frames, **fields}


def csv_text(stream: SyntheticStream) -> str:
    """The stream as CSV: t then one column per model joint."""
    lines = ["t," + ",".join(JOINT_NAMES)]
    lines += [f"{t:.4f}," + ",".join(f"{a:.6f}" for a in q)
              for t, q in zip(stream.times, stream.angles, strict=True)]
    return "\n".join(lines) + "\n"
