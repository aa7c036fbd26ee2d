"""Where the camera goes so that the hand and the object it holds fill the 3D view.

The points to show (samples of the hand's link primitives, each grown by its radius, and the
corners of the object's parts, over every grasp a command shows) are seen from a chosen
direction by a pinhole camera whose image "up" is the world's z (the viewer's orbit controls
keep it so). In the camera's basis (right r, up u, towards the camera w), a point at (x, y, z)
relative to the centre looked at, seen from distance d, lies at x / (d - z) and y / (d - z) in
the image plane; it is inside the image when both stay within tan(half field of view) / margin.
The centre is put in the middle of the points' extent across the image, and d is the least
distance at which every point is inside:

    d = max_i max(z_i + |x_i| / tx, z_i + |y_i| / ty),   tx, ty = tan(fov_x / 2), tan(fov_y / 2)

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
#: Room around the framed points (1.0: the outermost point touches the edge of the image).
DEFAULT_MARGIN = 1.1


@dataclass(frozen=True, slots=True)
class CameraPose:
    """Where the camera is and the point it looks at, in metres (world frame)."""

    position: NDArray[np.float64]
    look_at: NDArray[np.float64]


def box_corners(
    centres: ArrayLike, half_extents: ArrayLike, rotation: ArrayLike, translation: ArrayLike
) -> NDArray[np.float64]:
    """Given boxes in a local frame and that frame's pose, return their corners in the world.

    The boxes are centres (P, 3) and half extents (P, 3), the pose a rotation (3, 3) and translation
    (3,); the 8 P corners are (8 P, 3)."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    local = (np.asarray(centres, float)[:, None, :]
             + signs[None, :, :] * np.asarray(half_extents, float)[:, None, :]).reshape(-1, 3)
    return local @ np.asarray(rotation, float).T + np.asarray(translation, float)


def camera_basis(direction: ArrayLike) -> NDArray[np.float64]:
    """Given a direction from the centre to the camera, return the camera's basis (3, 3).

    Its rows are right, up and towards, with the image's up as close to the world's z as
    possible."""
    towards = np.asarray(direction, dtype=float)
    towards = towards / np.linalg.norm(towards)
    right = np.cross(-towards, UP)
    if np.linalg.norm(right) < 1e-9:  # looking straight along z: any right will do
        right = np.array([1.0, 0.0, 0.0])
    right = right / np.linalg.norm(right)
    return np.array([right, np.cross(towards, right), towards])


def frame_points(
    points: ArrayLike, direction: ArrayLike, *, vertical_fov: float, aspect: float,
    margin: float = DEFAULT_MARGIN, padding: ArrayLike = 0.0,
) -> CameraPose:
    """Given points (N, 3) and a view, return the nearest camera pose that shows every point.

    The view is a direction from the points to the camera, the camera's vertical field of view (rad)
    and aspect (width / height). Each point is grown by `padding` metres (one for all or (N,), the
    radius of the link it samples), with `margin` to spare."""
    cloud = np.asarray(points, dtype=float)
    padding = np.broadcast_to(np.asarray(padding, dtype=float), cloud.shape[:1])
    if cloud.ndim != 2 or cloud.shape[1] != 3 or len(cloud) == 0:
        raise ValueError(f"points must be a non-empty (N, 3) array, got shape {cloud.shape}")
    basis = camera_basis(direction)
    middle = (cloud.min(axis=0) + cloud.max(axis=0)) / 2
    local = (cloud - middle) @ basis.T  # (N, 3): right, up, towards the camera
    across = (local[:, :2].min(axis=0) + local[:, :2].max(axis=0)) / 2
    centre = middle + across @ basis[:2]
    x, y = np.abs(local[:, 0] - across[0]) + padding, np.abs(local[:, 1] - across[1]) + padding
    z = local[:, 2] + padding
    tan_y = np.tan(vertical_fov / 2) / margin
    tan_x = np.tan(vertical_fov / 2) * aspect / margin
    # 1 mm at least in front of the nearest point, however flat the cloud.
    distance = float(np.max(np.maximum(z + x / tan_x, z + y / tan_y)).clip(min=z.max() + 1e-3))
    return CameraPose(position=centre + distance * basis[2], look_at=centre)
