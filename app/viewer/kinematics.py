"""Forward kinematics of the hand and distances between its links and a held object, in numpy.

The hand is a tree of links joined by revolute or fixed joints (seed_data/hand/inhand_hand.urdf).
A link's pose in the root frame is its parent's pose times the joint's origin times a rotation
of the joint angle about the joint's axis: T_child = T_parent @ origin @ R(axis, q).

Distances use signed distance functions (negative inside): a hand link is a set of sample
points with radii (a phalanx cylinder, a knuckle sphere: points on the axis or the centre,
radius the shape's; a box: a grid over its volume, radius 0), so the signed distance between
a link and an object is min over its points of (object's signed distance at the point - radius).
A capsule swept along a phalanx and a sphere are exact in this form up to the sample spacing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import yourdfpy
from numpy.typing import NDArray

from app.viewer.postures import HandObject

SAMPLE_SPACING = 0.001  # m between sample points along a phalanx axis
BOX_SAMPLE_SPACING = 0.004  # m between grid points inside a box (its faces included)


@dataclass(frozen=True)
class KinematicTree:
    """Links in parent-before-child order and the joint that attaches each to its parent.

    parents: (L,) index of each link's parent, -1 for the root; origins: (L, 4, 4) joint origin
    in the parent's frame; axes: (L, 3) unit joint axis (zero for a fixed joint or the root);
    joints: the revolute joint's name per link, None for fixed joints and the root.
    """

    links: tuple[str, ...]
    parents: NDArray[np.int64]
    origins: NDArray[np.float64]
    axes: NDArray[np.float64]
    joints: tuple[str | None, ...]

    def index(self, link: str) -> int:
        """Given a link name, return its index in `links`."""
        return self.links.index(link)


@dataclass(frozen=True)
class LinkSamples:
    """Sample points of every link's shapes in its own frame, with radii.

    points: (P, 3); radii: (P,); link_of_point: (P,) index into the tree's links.
    """

    points: NDArray[np.float64]
    radii: NDArray[np.float64]
    link_of_point: NDArray[np.int64]


def kinematic_tree(urdf: yourdfpy.URDF) -> KinematicTree:
    """Given a loaded URDF, return its links and joints as arrays (revolute and fixed only)."""
    child_joint = {joint.child: joint for joint in urdf.robot.joints}
    root = urdf.base_link
    order = [root]
    children: dict[str, list[str]] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    for link in order:  # breadth first: parents come before children
        order.extend(children.get(link, []))
    parents, origins, axes, joints = [], [], [], []
    for link in order:
        joint = child_joint.get(link)
        if joint is None:
            parents.append(-1)
            origins.append(np.eye(4))
            axes.append(np.zeros(3))
            joints.append(None)
            continue
        if joint.type not in ("revolute", "fixed"):
            raise ValueError(f"joint {joint.name}: type {joint.type} is not supported")
        parents.append(order.index(joint.parent))
        origins.append(np.eye(4) if joint.origin is None else np.asarray(joint.origin, float))
        revolute = joint.type == "revolute"
        axis = np.asarray(joint.axis, float) if revolute else np.zeros(3)
        axes.append(axis / np.linalg.norm(axis) if revolute else axis)
        joints.append(joint.name if revolute else None)
    return KinematicTree(
        links=tuple(order),
        parents=np.array(parents, dtype=np.int64),
        origins=np.array(origins),
        axes=np.array(axes),
        joints=tuple(joints),
    )


def axis_rotations(axes: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Given unit axes (..., 3) and angles (...), return the (..., 4, 4) rotations (Rodrigues)."""
    x, y, z = axes[..., 0], axes[..., 1], axes[..., 2]
    c, s = np.cos(angles), np.sin(angles)
    t = 1.0 - c
    rotation = np.zeros((*np.shape(angles), 4, 4))
    rotation[..., 0, :3] = np.stack([c + x * x * t, x * y * t - z * s, x * z * t + y * s], -1)
    rotation[..., 1, :3] = np.stack([y * x * t + z * s, c + y * y * t, y * z * t - x * s], -1)
    rotation[..., 2, :3] = np.stack([z * x * t - y * s, z * y * t + x * s, c + z * z * t], -1)
    rotation[..., 3, 3] = 1.0
    return rotation


def joint_angles(
    tree: KinematicTree, configurations: Sequence[Mapping[str, float]]
) -> NDArray[np.float64]:
    """Given N configurations (joint name -> rad), return the (N, L) angle of each link's joint."""
    return np.array(
        [[0.0 if name is None else config.get(name, 0.0) for name in tree.joints]
         for config in configurations]
    )


def link_transforms(tree: KinematicTree, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Given (N, L) joint angles, return the (N, L, 4, 4) pose of every link in the root frame."""
    local = tree.origins[None] @ axis_rotations(np.broadcast_to(tree.axes, angles.shape + (3,)),
                                                 angles)
    poses = np.empty_like(local)
    for link, parent in enumerate(tree.parents):  # parents precede children
        poses[:, link] = local[:, link] if parent < 0 else poses[:, parent] @ local[:, link]
    return poses


def relative_transforms(poses: NDArray[np.float64], frame: int) -> NDArray[np.float64]:
    """Given (N, L, 4, 4) root-frame poses, return them in link `frame`'s coordinates."""
    return np.linalg.inv(poses[:, frame])[:, None] @ poses


def _segment_points(
    origin: NDArray[np.float64], half_length: float
) -> NDArray[np.float64]:
    """Given a visual's origin (4, 4) and half length, return points along its local z axis."""
    count = max(2, int(np.ceil(2 * half_length / SAMPLE_SPACING)) + 1)
    z = np.linspace(-half_length, half_length, count)
    local = np.column_stack([np.zeros(count), np.zeros(count), z, np.ones(count)])
    return (local @ origin.T)[:, :3]


def _box_grid(centre_transform: NDArray[np.float64], size: NDArray[np.float64]) -> NDArray:
    """Given a box's pose (4, 4) and size (3,), return grid points filling it, faces included."""
    axes = [np.linspace(-s / 2, s / 2, max(2, int(np.ceil(s / BOX_SAMPLE_SPACING)) + 1))
            for s in size]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return grid @ centre_transform[:3, :3].T + centre_transform[:3, 3]


def link_samples(urdf: yourdfpy.URDF, links: Sequence[str]) -> LinkSamples:
    """Given a URDF and link names, return sample points of those links' visual primitives.

    `link_of_point` indexes `links`.
    A cylinder of radius r and length l becomes points on its axis, radius r, over its length
    minus r at each end (so the rounded ends stay inside it); a sphere its centre, radius r.
    """
    points, radii, owners = [], [], []
    for index, name in enumerate(links):
        for visual in urdf.link_map[name].visuals:
            origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin, float)
            geometry = visual.geometry
            if geometry.sphere is not None:
                found = origin[None, :3, 3]
                radius = geometry.sphere.radius
            elif geometry.cylinder is not None:
                radius = geometry.cylinder.radius
                found = _segment_points(origin, max(0.0, geometry.cylinder.length / 2 - radius))
            elif geometry.box is not None:
                found = _box_grid(origin, np.asarray(geometry.box.size, float))
                radius = 0.0
            else:
                raise ValueError(f"link {name}: only box, sphere and cylinder visuals")
            points.append(found)
            radii.append(np.full(len(found), radius))
            owners.append(np.full(len(found), index))
    return LinkSamples(
        points=np.concatenate(points),
        radii=np.concatenate(radii),
        link_of_point=np.concatenate(owners).astype(np.int64),
    )


def posed_points(samples: LinkSamples, poses: NDArray[np.float64]) -> NDArray[np.float64]:
    """Given link samples and one configuration's (L, 4, 4) poses, return points (P, 3)."""
    transforms = poses[samples.link_of_point]
    return np.einsum("pij,pj->pi", transforms[:, :3, :3], samples.points) + transforms[:, :3, 3]


def primitive_signed_distance(
    shape: str, points: NDArray[np.float64], *, radius: float = 0.0, length: float = 0.0,
    size: Sequence[float] = (0.0, 0.0, 0.0),
) -> NDArray[np.float64]:
    """Given a primitive centred at 0 (cylinder along z) and points (P, 3), return distances.

    Negative inside: sphere |p| - r; cylinder with flat caps and box by the usual exact
    formulas (outside the distance to the surface, inside minus the depth).
    """
    if shape == "sphere":
        return np.linalg.norm(points, axis=1) - radius
    if shape == "cylinder":
        q = np.column_stack(
            [np.linalg.norm(points[:, :2], axis=1) - radius, np.abs(points[:, 2]) - length / 2]
        )
    else:
        q = np.abs(points) - np.asarray(size, float) / 2
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def object_signed_distance(
    obj: HandObject, rotation: NDArray[np.float64], position: NDArray[np.float64],
    points: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Given an object posed by (rotation, position) and points (P, 3), return signed distances."""
    local = (points - position) @ rotation  # into the object's frame
    return np.min(
        [primitive_signed_distance(part.shape, local - np.asarray(part.offset, float),
                                   radius=part.radius, length=part.length, size=part.size)
         for part in obj.parts],
        axis=0,
    )


def link_signed_distance(
    urdf: yourdfpy.URDF, link: str, pose: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Given a link of the URDF at pose (4, 4) and points (P, 3), return distances to its shapes."""
    distances = []
    for visual in urdf.link_map[link].visuals:
        origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin, float)
        transform = pose @ origin
        local = (points - transform[:3, 3]) @ transform[:3, :3]
        geometry = visual.geometry
        if geometry.sphere is not None:
            found = primitive_signed_distance("sphere", local, radius=geometry.sphere.radius)
        elif geometry.cylinder is not None:
            cylinder = geometry.cylinder
            found = primitive_signed_distance(
                "cylinder", local, radius=cylinder.radius, length=cylinder.length
            )
        else:
            found = primitive_signed_distance("box", local, size=geometry.box.size)
        distances.append(found)
    return np.min(distances, axis=0)


def link_distances(
    samples: LinkSamples, link_count: int, point_distances: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Given per-point object distances (P,), return each link's signed distance (L,).

    A link's distance is min over its points of (distance - radius); inf for a link without
    shapes.
    """
    result = np.full(link_count, np.inf)
    np.minimum.at(result, samples.link_of_point, point_distances - samples.radii)
    return result
