"""Forward kinematics of the hand URDF and the rule that places an object in a grasp.

Placement rule (documented in seed_data/hand/objects.toml): each grasp posture names the frames
of its two virtual fingers, VF1 (thumb tip or palm pad) and VF2 (the opposing fingers). With
c1, c2 their mean positions in the palm frame, the object's origin is put at (c1 + c2) / 2, its
local x axis along the opposition c2 - c1, and its local z (the long axis of pens, bottles,
handles) on the line closest to the posture's `object_axis` hint while orthogonal to x. When the
centre lies off the palm-pad-to-fingers line (thumb or side opposition), "outward" is the
direction from the palm pad to the centre orthogonal to x: local y is made to point outward (so
an object's bulk, offset along +y in its frame, lies outside the hand), and an object thicker
along x than the gap |c2 - c1| is pushed outward by the excess, so a large object pinched at the
fingertips rests against the fingers instead of swallowing them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np
import yourdfpy
from numpy.typing import NDArray
from viser import transforms as vtf

from app.viewer.hand_model import URDF_PATH
from app.viewer.postures import HandObject, Posture, grasp_posture, hand_object

PALM_FRAME = "palm"
PALM_PAD_FRAME = "palmpad"
MIN_OUTWARD = 0.005  # m; below this the grasp centre lies on the palm-to-fingers line


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the palm frame: position (3,) in metres and rotation matrix (3, 3)."""

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]


def load_hand(path: Path = URDF_PATH, *, with_meshes: bool = False) -> yourdfpy.URDF:
    """Given a URDF path, return it loaded with a scene graph (primitive meshes if asked)."""
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=with_meshes)


def frame_positions(
    urdf: yourdfpy.URDF, joints: Mapping[str, float], frames: Sequence[str]
) -> NDArray[np.float64]:
    """Given a configuration, return the (len(frames), 3) frame origins in the palm frame."""
    urdf.update_cfg(dict(joints))
    return np.array([urdf.get_transform(frame, PALM_FRAME)[:3, 3] for frame in frames])


def object_pose(urdf: yourdfpy.URDF, grasp: Posture, obj: HandObject) -> Pose:
    """Given a grasp posture and an object, return the object's pose by the placement rule."""
    c1 = frame_positions(urdf, grasp.joints, grasp.vf1).mean(axis=0)
    c2 = frame_positions(urdf, grasp.joints, grasp.vf2).mean(axis=0)
    opposition = c2 - c1
    gap = float(np.linalg.norm(opposition))
    x = opposition / gap
    hint = np.asarray(grasp.object_axis, dtype=float)
    z = hint - hint.dot(x) * x
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    centre = (c1 + c2) / 2
    palm_pad = frame_positions(urdf, grasp.joints, [PALM_PAD_FRAME])[0]
    outward = centre - palm_pad
    outward -= outward.dot(x) * x
    if np.linalg.norm(outward) > MIN_OUTWARD:
        if y.dot(outward) < 0.0:  # a half turn about x keeps z on the hint's line
            y, z = -y, -z
        push = max(0.0, obj.half_thickness() - gap / 2)
        centre = centre + push * outward / np.linalg.norm(outward)
    return Pose(position=centre, rotation=np.column_stack([x, y, z]))


def grasp_object_pose(urdf: yourdfpy.URDF, grasp_id: int, object_id: str) -> Pose:
    """Given a grasp id and an object id, return the stored object's pose in that grasp."""
    return object_pose(urdf, grasp_posture(grasp_id), hand_object(object_id))


def interpolate_pose(a: Pose, b: Pose, t: float) -> Pose:
    """Given two poses and t in [0, 1], return the pose t of the way (lerp and slerp)."""
    start, end = vtf.SO3.from_matrix(a.rotation), vtf.SO3.from_matrix(b.rotation)
    rotation = start @ vtf.SO3.exp(t * (start.inverse() @ end).log())
    return Pose(position=a.position + t * (b.position - a.position), rotation=rotation.as_matrix())


def sequence_object_poses(
    urdf: yourdfpy.URDF, grasp_ids: Sequence[int], object_id: str, steps_per_transition: int
) -> list[Pose]:
    """Given a grasp sequence, return the object pose of each frame of `sequence_frames`."""
    if not grasp_ids:
        return []
    keyframes = [grasp_object_pose(urdf, grasp_id, object_id) for grasp_id in grasp_ids]
    poses = [keyframes[0]]
    for a, b in pairwise(keyframes):
        poses.extend(
            interpolate_pose(a, b, k / steps_per_transition)
            for k in range(1, steps_per_transition + 1)
        )
    return poses
