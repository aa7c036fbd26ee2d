"""Forward kinematics of the hand URDF and the rule that places an object in a grasp.

Placement rule (documented in seed_data/hand/objects.toml): each grasp posture names the frames
of its two virtual fingers, VF1 (thumb tip or palm pad) and VF2 (the opposing fingers). A frame
on a phalanx's axis (a joint frame such as "ffmiddle") stands for the skin facing the other
virtual finger: it is moved by the phalanx's radius towards the other finger's mean frame
position (tip frames and the palm pad lie on the surface already). With c1, c2 the mean of
these contact points in the palm frame, the object's grip point (the point of the part the
grasp holds, seed_data/hand/objects.toml's grips; the origin for an object held as one piece)
is put at (c1 + c2) / 2, its local x axis along the opposition c2 - c1, and its local z (the
long axis of pens, bottles, handles) on the line closest to the posture's `object_axis` hint
while orthogonal to x. When the
centre lies off the palm-pad-to-fingers line (thumb or side opposition), "outward" is the
direction from the palm pad to the centre orthogonal to x: local y is made to point outward (so
an object's bulk, offset along +y in its frame, lies outside the hand), and a held part thicker
along x than the gap |c2 - c1| is pushed outward by the excess, so a large object pinched at the
fingertips rests against the fingers instead of swallowing them. Last, the palm: the object is
slid along the palm's normal until it just touches the palm's surface, when it would otherwise
pass through the palm, or when the grasp's object rests on the palm (`palm_contact`, the palm
grasps of grasps.csv) but lies short of it; a slide longer than SLIDE_RANGE is not made.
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
from app.viewer.kinematics import (
    KinematicTree,
    joint_angles,
    kinematic_tree,
    link_samples,
    link_transforms,
    object_signed_distance,
    relative_transforms,
)
from app.viewer.postures import HandObject, Posture, grasp_posture, hand_object, held_posture

PALM_FRAME = "palm"
PALM_PAD_FRAME = "palmpad"
MIN_OUTWARD = 0.005  # m; below this the grasp centre lies on the palm-to-fingers line
PALM_NORMAL = np.array([0.0, -1.0, 0.0])  # out of the palm's palmar side (palm frame)
SLIDE_RANGE = 0.15  # m; the farthest the object is slid along PALM_NORMAL to meet the palm
SLIDE_STEP = 0.005  # m; the search step towards the palm before bisecting
SLIDE_BISECTIONS = 16  # halvings of the bracket: 0.15 m / 2**16 is about 2 micrometres


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the palm frame: position (3,) in metres and rotation matrix (3, 3)."""

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]


def load_hand(path: Path = URDF_PATH, *, with_meshes: bool = False) -> yourdfpy.URDF:
    """Given a URDF path, return it loaded with a scene graph (primitive meshes if asked)."""
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=with_meshes)


@dataclass(frozen=True)
class HandGeometry:
    """What placement needs of a hand model: its kinematic tree and the palm's sample points."""

    tree: KinematicTree
    palm_points: NDArray[np.float64]
    palm_radii: NDArray[np.float64]
    skin_radii: dict[str, float]


_GEOMETRY: dict[int, tuple[yourdfpy.URDF, HandGeometry]] = {}


def hand_geometry(urdf: yourdfpy.URDF) -> HandGeometry:
    """Given a loaded hand, return its HandGeometry (built once per model object)."""
    if id(urdf) not in _GEOMETRY:  # the model is kept with it, so its id is not reused
        samples = link_samples(urdf, (PALM_FRAME,))
        skin = {link.name: skin_radius(link) for link in urdf.robot.links}
        geometry = HandGeometry(kinematic_tree(urdf), samples.points, samples.radii, skin)
        _GEOMETRY[id(urdf)] = (urdf, geometry)
    return _GEOMETRY[id(urdf)][1]


def skin_radius(link: yourdfpy.Link) -> float:
    """Given a link, return the radius of the phalanx cylinder it carries (0 for none)."""
    for visual in link.visuals:
        if visual.geometry.cylinder is not None:
            return float(visual.geometry.cylinder.radius)
    return 0.0


def frame_positions(
    urdf: yourdfpy.URDF, joints: Mapping[str, float], frames: Sequence[str]
) -> NDArray[np.float64]:
    """Given a configuration, return the (len(frames), 3) frame origins in the palm frame."""
    tree = hand_geometry(urdf).tree
    poses = relative_transforms(link_transforms(tree, joint_angles(tree, [joints])),
                                tree.index(PALM_FRAME))[0]
    return poses[[tree.index(frame) for frame in frames], :3, 3]


def slide_to_palm(
    urdf: yourdfpy.URDF, obj: HandObject, rotation: NDArray[np.float64], centre: NDArray,
    *, touch: bool,
) -> NDArray[np.float64]:
    """Given an object's pose, return its centre slid along PALM_NORMAL to just touch the palm.

    The shifts t at which a convex object overlaps the convex palm form one interval; its upper
    end (the object just outside the palm) is found by bisection. Without overlap at t = 0 the
    object is moved towards the palm only if `touch`, and only if it meets the palm within
    SLIDE_RANGE.
    """
    geometry = hand_geometry(urdf)

    def distances(shifts: NDArray[np.float64]) -> NDArray[np.float64]:
        """The object's distance to the palm when moved by each shift along PALM_NORMAL."""
        # Moving the object by s is moving the palm's points by -s.
        points = geometry.palm_points[None] - shifts[:, None, None] * PALM_NORMAL
        signed = object_signed_distance(obj, rotation, centre, points.reshape(-1, 3))
        return np.min(signed.reshape(len(shifts), -1) - geometry.palm_radii, axis=1)

    def distance(shift: float) -> float:
        """The object's distance to the palm when moved by one shift."""
        return float(distances(np.array([shift]))[0])

    if distance(0.0) < 0.0:
        inside, outside = 0.0, SLIDE_RANGE
    elif touch:
        shifts = -np.arange(1, int(SLIDE_RANGE / SLIDE_STEP) + 1) * SLIDE_STEP
        overlapping = np.flatnonzero(distances(shifts) < 0.0)
        if len(overlapping) == 0:
            return centre
        inside, outside = float(shifts[overlapping[0]]), 0.0
    else:
        return centre
    if distance(outside) < 0.0:
        return centre
    for _ in range(SLIDE_BISECTIONS):
        middle = (inside + outside) / 2
        inside, outside = (middle, outside) if distance(middle) < 0.0 else (inside, middle)
    return centre + outside * PALM_NORMAL


def _facing(
    positions: NDArray[np.float64], radii: NDArray[np.float64], towards: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Given frame positions (F, 3) on axes of these radii, return skin points facing `towards`."""
    directions = towards - positions
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return positions + radii[:, None] * directions


def object_pose(urdf: yourdfpy.URDF, grasp: Posture, obj: HandObject) -> Pose:
    """Given a grasp posture and an object, return the object's pose by the placement rule."""
    frames = (*grasp.vf1, *grasp.vf2, PALM_PAD_FRAME)
    positions = frame_positions(urdf, grasp.joints, frames)
    skin = hand_geometry(urdf).skin_radii
    radii = np.array([skin[frame] for frame in frames])
    first, second = positions[: len(grasp.vf1)], positions[len(grasp.vf1) : -1]
    c1 = _facing(first, radii[: len(grasp.vf1)], second.mean(axis=0)).mean(axis=0)
    c2 = _facing(second, radii[len(grasp.vf1) : -1], first.mean(axis=0)).mean(axis=0)
    palm_pad = positions[-1]
    opposition = c2 - c1
    gap = float(np.linalg.norm(opposition))
    x = opposition / gap
    hint = np.asarray(grasp.object_axis, dtype=float)
    z = hint - hint.dot(x) * x
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    centre = (c1 + c2) / 2
    outward = centre - palm_pad
    outward -= outward.dot(x) * x
    if np.linalg.norm(outward) > MIN_OUTWARD:
        if y.dot(outward) < 0.0:  # a half turn about x keeps z on the hint's line
            y, z = -y, -z
        push = max(0.0, obj.half_thickness() - gap / 2)
        centre = centre + push * outward / np.linalg.norm(outward)
    rotation = np.column_stack([x, y, z])
    origin = centre - rotation @ np.asarray(obj.grip_point, dtype=float)
    origin = slide_to_palm(urdf, obj, rotation, origin, touch=grasp.palm_contact)
    return Pose(position=origin, rotation=rotation)


def grasp_object_pose(urdf: yourdfpy.URDF, grasp_id: int, object_id: str) -> Pose:
    """Given a grasp id and an object id, return the object's pose in that grasp.

    It is the pair's fitted pose (seed_data/hand/held_postures.toml), else by the placement rule."""
    held = held_posture(grasp_id, object_id)
    if held is not None:
        return Pose(position=np.array(held.position),
                    rotation=vtf.SO3(np.array(held.wxyz)).as_matrix())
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
