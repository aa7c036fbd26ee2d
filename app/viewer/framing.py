"""Where the camera goes so that the hand and the object it holds fill the 3D view.

The points to show (the hand's joints and fingertips, the corners of the object's parts, over
every grasp a command shows) are enclosed in a sphere about the centre of their bounding box;
the camera looks at that centre from a chosen direction, far enough that the sphere fits the
narrower of the two fields of view: a sphere of radius r seen from distance d subtends a cone
of half angle asin(r / d), so d = margin * r / sin(half_fov) keeps every point in the image
whatever the camera's roll.

World frame of the hand model (app/viewer/hand_model.py): z along the forearm towards the
fingers, x towards the thumb, -y out of the palm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

CameraView = Literal["reset", "palm", "side", "top"]

#: Directions from the framed centre to the camera, by view. "reset" is the default: between
#: the palmar side and the thumb side, a little above; "top" looks down the fingers, tilted
#: towards the palm (straight down the z axis is the orbit controls' pole).
VIEW_DIRECTIONS: dict[CameraView, tuple[float, float, float]] = {
    "reset": (0.6, -0.72, 0.3),
    "palm": (0.0, -1.0, 0.15),
    "side": (1.0, 0.0, 0.15),
    "top": (0.0, -0.35, 1.0),
}
UP = (0.0, 0.0, 1.0)
#: Room around the framed points (1.0: the bounding sphere touches the image's shorter side).
DEFAULT_MARGIN = 1.1


@dataclass(frozen=True, slots=True)
class CameraPose:
    """Where the camera is and the point it looks at, in metres (world frame)."""

    position: NDArray[np.float64]
    look_at: NDArray[np.float64]


def box_corners(
    centres: ArrayLike, half_extents: ArrayLike, rotation: ArrayLike, translation: ArrayLike
) -> NDArray[np.float64]:
    """Given boxes in a local frame, centres (P, 3) and half extents (P, 3), and that frame's
    pose (rotation (3, 3), translation (3,)), return their 8 P corners (8 P, 3) in the world."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    local = (np.asarray(centres, float)[:, None, :]
             + signs[None, :, :] * np.asarray(half_extents, float)[:, None, :]).reshape(-1, 3)
    return local @ np.asarray(rotation, float).T + np.asarray(translation, float)


def frame_points(
    points: ArrayLike, direction: ArrayLike, *, vertical_fov: float, aspect: float,
    margin: float = DEFAULT_MARGIN, padding: float = 0.0,
) -> CameraPose:
    """Given points (N, 3), a direction from them to the camera, the camera's vertical field of
    view (rad) and aspect (width / height), return the pose that shows every point, each
    grown by `padding` metres (the radius of a finger), with `margin` to spare."""
    cloud = np.asarray(points, dtype=float)
    if cloud.ndim != 2 or cloud.shape[1] != 3 or len(cloud) == 0:
        raise ValueError(f"points must be a non-empty (N, 3) array, got shape {cloud.shape}")
    towards = np.asarray(direction, dtype=float)
    towards = towards / np.linalg.norm(towards)
    centre = (cloud.min(axis=0) + cloud.max(axis=0)) / 2
    radius = float(np.linalg.norm(cloud - centre, axis=1).max()) + padding
    half_vertical = vertical_fov / 2
    half_horizontal = np.arctan(np.tan(half_vertical) * aspect)
    half_angle = min(half_vertical, float(half_horizontal))
    distance = margin * max(radius, 1e-3) / np.sin(half_angle)
    return CameraPose(position=centre + distance * towards, look_at=centre)
