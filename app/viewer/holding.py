"""Whether a hand posture holds an object the way its grasp type says, by the hand's geometry.

A posture holds its object in grasp g when, with signed distances from the URDF's primitives
(app/viewer/kinematics.py):
- every digit g holds with (grasps.csv: the VF2 digits, the thumb where thumb_contact is yes,
  the index in side opposition) lies within CONTACT_GAP of the part g holds (the held part's
  primitives, seed_data/hand/objects.toml's grips: a mug's handle, not its body);
- a digit the grasp lays along the object (ALONG: the index of Feix 17) touches the held part
  and its middle phalanx lies within ALONG_ANGLE of the object's long axis (local z);
- every other digit stays farther than CONTACT_GAP from it, unless it is one of the VF3 digits
  Feix lists in parentheses (those may touch);
- no link passes deeper than SKIN_DEPTH into it;
- the palm lies within CONTACT_GAP of it exactly when grasps.csv's palm_contact says so (of the
  held part when it must touch, of the whole object when it must not);
- seen from the viewer's default camera direction, the object covers at most MAX_HIDDEN of the
  hand's pixels.

The last is measured by casting one orthographic ray per pixel of a grid over the hand's
outline along the default view direction and sphere tracing the hand's and the object's signed
distance fields: a hand pixel is hidden when the ray meets the object before the hand.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

import numpy as np
import yourdfpy
from numpy.typing import NDArray

from app.model.taxonomy import Grasp
from app.viewer.framing import VIEW_DIRECTIONS, camera_basis
from app.viewer.kinematics import (
    KinematicTree,
    LinkSamples,
    joint_angles,
    kinematic_tree,
    link_distances,
    link_samples,
    link_transforms,
    object_signed_distance,
    posed_points,
    primitive_signed_distance,
)
from app.viewer.placement import load_hand
from app.viewer.postures import HandObject, JointConfig

# Skin gives by a few millimetres and the hand is drawn from coarse primitives: a digit within
# CONTACT_GAP of the object touches it, and a link may press SKIN_DEPTH into it.
CONTACT_GAP = 0.003  # m
SKIN_DEPTH = 0.003  # m
MAX_HIDDEN = 0.5  # the largest share of the hand's pixels the object may cover
DIGITS = ("th", "ff", "mf", "rf", "lf")  # Feix digit 1 (thumb) .. 5 (little finger)
PALM = "palm"
PIXELS = 32  # rays across the hand's outline, each way
TRACE_STEPS = 40  # sphere-tracing iterations per ray
HIT = 0.0005  # m; a ray closer than this to a surface has met it
_PARENTHESES = re.compile(r"\(+([^()]*)\)+")
# Feix 17, Index Finger Extension: the index lies extended along the tool's handle, on top of
# it; its middle phalanx within ALONG_ANGLE of the handle's axis.
ALONG = {17: "ff"}
ALONG_LINK = {"ff": "ffmiddle"}
ALONG_ANGLE = np.radians(30.0)


@dataclass(frozen=True)
class GraspContacts:
    """Where a grasp touches its object: digits that must, digits that may, the palm, and the
    digit laid along the object's long axis (None for most grasps)."""

    required: frozenset[str]
    allowed: frozenset[str]
    palm: bool
    along: str | None = None


def _digits(numbers: frozenset[int]) -> frozenset[str]:
    """Given Feix digit numbers 1..5, return their URDF prefixes (th, ff, mf, rf, lf)."""
    return frozenset(DIGITS[number - 1] for number in numbers)


def vf3_digits(virtual_fingers: str) -> frozenset[int]:
    """Given a Feix virtual-finger field such as "2-5 (1)", return the digits in parentheses."""
    numbers: set[int] = set()
    for group in _PARENTHESES.findall(virtual_fingers):
        bounds = [int(n) for n in re.findall(r"\d", group)]
        numbers.update(range(bounds[0], bounds[-1] + 1) if "-" in group else bounds)
    return frozenset(numbers)


def grasp_contacts(grasp: Grasp) -> GraspContacts:
    """Given a taxonomy grasp, return the digits and palm that touch its object."""
    required = set(grasp.fingers) | ({1} if grasp.thumb_contact else set())
    along = ALONG.get(grasp.id)
    digits = _digits(frozenset(required)) | ({along} if along else frozenset())
    return GraspContacts(
        required=digits,
        allowed=_digits(vf3_digits(grasp.virtual_fingers)) - digits,
        palm=grasp.palm_contact,
        along=along,
    )


@dataclass(frozen=True)
class HandShapes:
    """The hand's primitives for distances: tree, link samples, link digits and visuals.

    The tree is the kinematic tree; each link's digit is a DIGITS prefix, PALM, or "" for the
    forearm and wrist; the visuals are by shape."""

    tree: KinematicTree
    samples: LinkSamples
    digit_of_link: tuple[str, ...]
    spheres: tuple[tuple[int, NDArray[np.float64], float], ...]
    cylinders: tuple[tuple[int, NDArray[np.float64], float, float], ...]
    boxes: tuple[tuple[int, NDArray[np.float64], NDArray[np.float64]], ...]


def _digit_of(link: str) -> str:
    """Given a link name, return its digit prefix, PALM, or "" (forearm, wrist, frames)."""
    if link[:2] in DIGITS:
        return link[:2]
    return PALM if link == PALM else ""


def hand_shapes(urdf: yourdfpy.URDF) -> HandShapes:
    """Given a loaded hand, return its HandShapes."""
    tree = kinematic_tree(urdf)
    spheres, cylinders, boxes = [], [], []
    for index, name in enumerate(tree.links):
        for visual in urdf.link_map[name].visuals:
            origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin, float)
            geometry = visual.geometry
            if geometry.sphere is not None:
                spheres.append((index, origin, float(geometry.sphere.radius)))
            elif geometry.cylinder is not None:
                cylinder = geometry.cylinder
                cylinders.append((index, origin, float(cylinder.radius), float(cylinder.length)))
            else:
                boxes.append((index, origin, np.asarray(geometry.box.size, float)))
    return HandShapes(
        tree=tree,
        samples=link_samples(urdf, tree.links),
        digit_of_link=tuple(_digit_of(link) for link in tree.links),
        spheres=tuple(spheres),
        cylinders=tuple(cylinders),
        boxes=tuple(boxes),
    )


@cache
def default_hand_shapes() -> HandShapes:
    """Return the HandShapes of the stored hand URDF (built once)."""
    return hand_shapes(load_hand())


@dataclass(frozen=True)
class HoldingCheck:
    """A holding check's measures and the conditions it failed, in words.

    The measures are each digit's and the palm's distance to the object and to its held part (m),
    the deepest link and its depth (m, negative inside), and the share of hand pixels the object
    hides. The failed conditions are empty when the posture holds the object."""

    gaps: dict[str, float]
    held_gaps: dict[str, float]
    deepest_link: str
    deepest: float
    hidden: float
    failures: tuple[str, ...]

    @property
    def passed(self) -> bool:
        """Whether every condition holds."""
        return not self.failures


def hand_poses(shapes: HandShapes, joints: JointConfig) -> NDArray[np.float64]:
    """Given a configuration, return every link's (L, 4, 4) pose in the root (forearm) frame."""
    return link_transforms(shapes.tree, joint_angles(shapes.tree, [joints]))[0]


def link_gaps(
    shapes: HandShapes, poses: NDArray[np.float64], obj: HandObject,
    rotation: NDArray[np.float64], position: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Given link poses and the object's pose, return each link's signed distance to it.

    Both poses are in one frame; the distances are (L,), in m."""
    points = posed_points(shapes.samples, poses)
    signed = object_signed_distance(obj, rotation, position, points)
    return link_distances(shapes.samples, len(shapes.tree.links), signed)


def along_angle(shapes: HandShapes, poses: NDArray[np.float64], digit: str,
                rotation: NDArray[np.float64]) -> float:
    """Given link poses and the object's rotation in one frame, return the angle (rad) between
    the digit's ALONG_LINK phalanx and the object's long axis, either way along it."""
    phalanx = poses[shapes.tree.index(ALONG_LINK[digit])][:3, 2]
    return float(np.arccos(min(1.0, abs(float(phalanx @ rotation[:, 2])))))


def digit_gaps(shapes: HandShapes, gaps: NDArray[np.float64]) -> dict[str, float]:
    """Given each link's distance (L,), return each digit's and the palm's nearest distance."""
    nearest: dict[str, float] = {}
    for digit, gap in zip(shapes.digit_of_link, gaps, strict=True):
        if digit:
            nearest[digit] = min(nearest.get(digit, np.inf), float(gap))
    return nearest


def hand_signed_distance(
    shapes: HandShapes, poses: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Given link poses (L, 4, 4) and points (P, 3), return the hand's signed distance at each.

    Both are in one frame; the wrist and forearm are left out: they are not the hand."""
    best = np.full(len(points), np.inf)
    for index, origin, radius in shapes.spheres:
        if shapes.digit_of_link[index]:
            centre = (poses[index] @ origin)[:3, 3]
            best = np.minimum(best, np.linalg.norm(points - centre, axis=1) - radius)
    for index, origin, radius, length in shapes.cylinders:
        if shapes.digit_of_link[index]:
            transform = poses[index] @ origin
            local = (points - transform[:3, 3]) @ transform[:3, :3]
            best = np.minimum(best, primitive_signed_distance(
                "cylinder", local, radius=radius, length=length))
    for index, origin, size in shapes.boxes:
        if shapes.digit_of_link[index]:
            transform = poses[index] @ origin
            local = (points - transform[:3, 3]) @ transform[:3, :3]
            best = np.minimum(best, primitive_signed_distance("box", local, size=size))
    return best


def _trace(distance, origins: NDArray[np.float64], direction: NDArray[np.float64],
           far: float) -> NDArray[np.float64]:
    """Given a signed distance, ray origins (R, 3) and a direction, return each ray's hit.

    The hit is the ray's distance to its first hit, inf where it meets nothing within `far`."""
    travelled = np.zeros(len(origins))
    for _ in range(TRACE_STEPS):
        step = distance(origins + travelled[:, None] * direction)
        travelled = np.where(step > HIT, travelled + step, travelled)
    final = distance(origins + travelled[:, None] * direction)
    return np.where((final <= 2 * HIT) & (travelled <= far), travelled, np.inf)


def hidden_share(
    shapes: HandShapes, poses: NDArray[np.float64], obj: HandObject,
    rotation: NDArray[np.float64], position: NDArray[np.float64],
) -> float:
    """Given link poses and the object's pose, return the share of the hand the object hides.

    The poses are in the root frame; the share is of the hand's pixels seen along the default view
    direction."""
    basis = camera_basis(VIEW_DIRECTIONS["reset"])
    hand_points = posed_points(shapes.samples, poses)
    local = hand_points @ basis.T
    reach = float(np.max(shapes.samples.radii))
    low, high = local.min(axis=0) - reach, local.max(axis=0) + reach
    across = np.linspace(low[0], high[0], PIXELS)
    up = np.linspace(low[1], high[1], PIXELS)
    grid = np.stack(np.meshgrid(across, up, indexing="ij"), -1).reshape(-1, 2)
    start = high[2] + 0.3  # in front of the hand and, well enough, the object
    origins = grid[:, :1] * basis[0] + grid[:, 1:] * basis[1] + start * basis[2]
    ray = -basis[2]
    far = start - low[2] + 0.01
    hand_hits = _trace(lambda p: hand_signed_distance(shapes, poses, p), origins, ray, far)
    shown = np.isfinite(hand_hits)
    if not shown.any():
        return 0.0
    object_hits = _trace(lambda p: object_signed_distance(obj, rotation, position, p),
                         origins[shown], ray, far)
    return float(np.mean(object_hits < hand_hits[shown]))


def check_holding(
    shapes: HandShapes, contacts: GraspContacts, joints: JointConfig, obj: HandObject,
    rotation: NDArray[np.float64], position: NDArray[np.float64],
) -> HoldingCheck:
    """Given a configuration and the object's pose, return the grasp's holding check.

    The object's pose is in the palm frame; the grasp is the one whose contacts are given."""
    world = hand_poses(shapes, joints)
    palm = world[shapes.tree.index(PALM)]
    in_palm = np.linalg.inv(palm) @ world
    gaps = link_gaps(shapes, in_palm, obj, rotation, position)
    nearest = digit_gaps(shapes, gaps)
    held = nearest if obj.held is None else digit_gaps(
        shapes, link_gaps(shapes, in_palm, obj.held_part(), rotation, position))
    failures = []
    for digit in DIGITS:
        if digit in contacts.required and held[digit] > CONTACT_GAP:
            failures.append(f"{digit} {1000 * held[digit]:.1f} mm off")
        if digit not in contacts.required | contacts.allowed and nearest[digit] <= CONTACT_GAP:
            failures.append(f"{digit} touches ({1000 * nearest[digit]:.1f} mm)")
    if contacts.palm and held[PALM] > CONTACT_GAP:
        failures.append(f"palm {1000 * held[PALM]:.1f} mm off")
    if not contacts.palm and nearest[PALM] <= CONTACT_GAP:
        failures.append(f"palm {1000 * nearest[PALM]:.1f} mm touching")
    if contacts.along is not None:
        angle = along_angle(shapes, in_palm, contacts.along, rotation)
        if angle > ALONG_ANGLE:
            failures.append(f"{contacts.along} {np.degrees(angle):.0f} deg off the long axis")
    deepest = int(np.argmin(gaps))
    if gaps[deepest] < -SKIN_DEPTH:
        failures.append(f"{shapes.tree.links[deepest]} {-1000 * gaps[deepest]:.1f} mm deep")
    hidden = hidden_share(shapes, world, obj, palm[:3, :3] @ rotation,
                          palm[:3, :3] @ position + palm[:3, 3])
    if hidden > MAX_HIDDEN:
        failures.append(f"hides {100 * hidden:.0f}% of the hand")
    return HoldingCheck(gaps=nearest, held_gaps=held, deepest_link=shapes.tree.links[deepest],
                        deepest=float(gaps[deepest]), hidden=hidden, failures=tuple(failures))
