"""Hand postures for the 33 Feix grasp types and the viewer's object primitives.

Also joint-space interpolation between grasps.

The paper (Sec. IV) executes a grasp sequence by interpolating joint angles from one grasp to
the next; `interpolate` and `sequence_frames` do exactly that, linearly in joint space.
Postures are stored in degrees in seed_data/hand/postures.toml and returned in radians. The
postures fitted to each allowed (object, grasp) pair (`inhand viewer fit`, app/viewer/fitting.py)
are stored with the object's pose in seed_data/hand/held_postures.toml; a grasp shown holding
an object takes that pair's posture, and its taxonomy posture where the pair has none.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cache
from itertools import pairwise
from pathlib import Path
from typing import Any, Literal

from app.resources import SEED_DIR

HAND_DIR = SEED_DIR / "hand"
POSTURES_PATH = HAND_DIR / "postures.toml"
OBJECTS_PATH = HAND_DIR / "objects.toml"
HELD_POSTURES_PATH = HAND_DIR / "held_postures.toml"

Vec3 = tuple[float, float, float]
JointConfig = dict[str, float]

# The TOML stores each posture as one short list per digit; these are the joints of each list.
JOINT_GROUPS: dict[str, tuple[str, ...]] = {
    "wr": ("WRJ2", "WRJ1"),
    "ff": ("FFJ4", "FFJ3", "FFJ2", "FFJ1"),
    "mf": ("MFJ4", "MFJ3", "MFJ2", "MFJ1"),
    "rf": ("RFJ4", "RFJ3", "RFJ2", "RFJ1"),
    "lf": ("LFJ5", "LFJ4", "LFJ3", "LFJ2", "LFJ1"),
    "th": ("THJ5", "THJ4", "THJ3", "THJ2", "THJ1"),
}
JOINT_NAMES: tuple[str, ...] = tuple(name for group in JOINT_GROUPS.values() for name in group)
GRASP_IDS: tuple[int, ...] = tuple(range(1, 34))


@dataclass(frozen=True)
class Posture:
    """One hand posture: joint angles (rad), its virtual fingers' frames, how it holds its object.

    object_axis: the palm-frame direction the object's long axis lies closest to;
    palm_contact: whether the object rests on the palm (grasps.csv's palm_contact);
    holds: the id of the object (seed_data/hand/objects.toml) the posture is shaped around.
    """

    key: str
    name: str
    joints: JointConfig
    vf1: tuple[str, ...]
    vf2: tuple[str, ...]
    object_axis: Vec3
    palm_contact: bool
    holds: str | None


@dataclass(frozen=True)
class PostureSet:
    """The open rest posture and one posture per grasp id 1..33."""

    open: Posture
    grasps: dict[int, Posture]


@dataclass(frozen=True)
class Primitive:
    """A sphere (radius), cylinder along z (radius, length) or box (size) at an offset."""

    shape: Literal["sphere", "cylinder", "box"]
    color: tuple[int, int, int]
    offset: Vec3
    radius: float = 0.0
    length: float = 0.0
    size: Vec3 = (0.0, 0.0, 0.0)

    def half_extent(self, axis: int) -> float:
        """Given a local axis index 0..2, return the primitive's extent beyond its centre."""
        if self.shape == "sphere":
            return self.radius
        if self.shape == "cylinder":
            return self.length / 2 if axis == 2 else self.radius
        return self.size[axis] / 2


@dataclass(frozen=True)
class Grip:
    """Where the hand holds one part of an object (seed_data/objects.toml's parts).

    part: the part's name; primitives: the indices of the object's primitives that make it;
    point: the grip point in the object's frame, the point placed between the virtual fingers."""

    part: str
    primitives: tuple[int, ...]
    point: Vec3


@dataclass(frozen=True)
class HandObject:
    """An object of the paper's Fig. 2 as a compound of primitives in its own frame.

    grips: where each of its parts is held; held: the grip of the part a grasp holds, None for
    an object held as one piece (its origin the grip point)."""

    id: str
    name: str
    parts: tuple[Primitive, ...]
    grips: tuple[Grip, ...] = ()
    held: Grip | None = None

    def holding(self, part: str | None) -> HandObject:
        """Given the name of the part a grasp holds (None: the whole object), return the object
        held by that part's grip."""
        if part is None or not self.grips:
            return replace(self, held=None)
        for grip in self.grips:
            if grip.part == part:
                return replace(self, held=grip)
        raise ValueError(f"object {self.id!r} has no grip for part {part!r}")

    @property
    def grip_point(self) -> Vec3:
        """The point of the object's frame placed between the virtual fingers."""
        return (0.0, 0.0, 0.0) if self.held is None else self.held.point

    def held_part(self) -> HandObject:
        """Return the primitives of the held part alone, the whole object if none is held."""
        if self.held is None:
            return self
        return HandObject(id=self.id, name=self.name,
                          parts=tuple(self.parts[index] for index in self.held.primitives))

    def half_thickness(self) -> float:
        """Return the held part's extent along its local x (the opposition axis) from the grip
        point."""
        x = self.grip_point[0]
        return max(abs(part.offset[0] - x) + part.half_extent(0)
                   for part in self.held_part().parts)


@dataclass(frozen=True)
class HeldPosture:
    """A posture fitted to one (object, grasp) pair: the joints and the object's pose.

    The joints are in rad; the object's pose is in the palm frame, position (m) and rotation as a
    unit quaternion (w, x, y, z)."""

    object_id: str
    grasp_id: int
    joints: JointConfig
    position: Vec3
    wxyz: tuple[float, float, float, float]


def _joint_config(key: str, entry: Mapping[str, Any]) -> JointConfig:
    """Given one TOML table with a list of degrees per digit, return its joints in radians."""
    joints: JointConfig = {}
    for group, names in JOINT_GROUPS.items():
        values = entry[group]
        if len(values) != len(names):
            raise ValueError(f"posture {key}: '{group}' needs {len(names)} angles")
        joints.update({n: math.radians(float(v)) for n, v in zip(names, values, strict=True)})
    return joints


def joint_table(joints: Mapping[str, float]) -> dict[str, list[float]]:
    """Given joints in radians, return them as the TOML's lists of degrees per digit."""
    return {group: [round(math.degrees(joints[name]), 2) for name in names]
            for group, names in JOINT_GROUPS.items()}


def load_held_postures(path: Path = HELD_POSTURES_PATH) -> dict[tuple[str, int], HeldPosture]:
    """Given a held-postures TOML file, return its postures by (object id, grasp id)."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    held: dict[tuple[str, int], HeldPosture] = {}
    for entry in data.get("held", ()):
        key = (str(entry["object"]), int(entry["grasp"]))
        x, y, z = (float(v) for v in entry["position"])
        w, i, j, k = (float(v) for v in entry["wxyz"])
        held[key] = HeldPosture(object_id=key[0], grasp_id=key[1],
                                joints=_joint_config(f"{key[0]}-{key[1]}", entry),
                                position=(x, y, z), wxyz=(w, i, j, k))
    return held


def _posture(key: str, entry: Mapping[str, Any]) -> Posture:
    """Given one TOML table, return its Posture with angles converted to radians."""
    joints = _joint_config(key, entry)
    x, y, z = (float(v) for v in entry.get("object_axis", (1.0, 0.0, 0.0)))
    return Posture(
        key=key,
        name=str(entry["name"]),
        joints=joints,
        vf1=tuple(str(frame) for frame in entry.get("vf1", ())),
        vf2=tuple(str(frame) for frame in entry.get("vf2", ())),
        object_axis=(x, y, z),
        palm_contact=bool(entry.get("palm_contact", False)),
        holds=str(entry["holds"]) if "holds" in entry else None,
    )


def load_postures(path: Path = POSTURES_PATH) -> PostureSet:
    """Given a postures TOML file, return its open posture and grasp postures."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    grasps = {int(entry["id"]): _posture(str(entry["id"]), entry) for entry in data["grasp"]}
    if sorted(grasps) != list(GRASP_IDS):
        raise ValueError(f"{path}: expected postures for grasps 1..33, got {sorted(grasps)}")
    return PostureSet(open=_posture("open", data["open"]), grasps=grasps)


def _vec3(values: Sequence[float]) -> Vec3:
    """Given three numbers from TOML, return them as a Vec3 of floats."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def load_objects(path: Path = OBJECTS_PATH) -> dict[str, HandObject]:
    """Given an objects TOML file, return its objects by id."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    objects: dict[str, HandObject] = {}
    for entry in data["object"]:
        parts = tuple(
            Primitive(
                shape=part["shape"],
                color=tuple(part["color"]),
                offset=tuple(part.get("offset", (0.0, 0.0, 0.0))),
                radius=float(part.get("radius", 0.0)),
                length=float(part.get("length", 0.0)),
                size=tuple(part.get("size", (0.0, 0.0, 0.0))),
            )
            for part in entry["part"]
        )
        grips = tuple(
            Grip(part=str(grip["part"]),
                 primitives=tuple(int(index) for index in grip["primitives"]),
                 point=_vec3(grip["point"]))
            for grip in entry.get("grip", ())
        )
        for grip in grips:
            if not grip.primitives or not all(0 <= i < len(parts) for i in grip.primitives):
                raise ValueError(f"{path}: object {entry['id']}: grip {grip.part!r} names "
                                 f"primitives {list(grip.primitives)} of {len(parts)}")
        objects[entry["id"]] = HandObject(id=entry["id"], name=entry["name"], parts=parts,
                                          grips=grips)
    return objects


@cache
def default_postures() -> PostureSet:
    """Return the stored posture set (read once)."""
    return load_postures()


@cache
def default_objects() -> dict[str, HandObject]:
    """Return the stored object primitives (read once)."""
    return load_objects()


@cache
def default_held_postures() -> dict[tuple[str, int], HeldPosture]:
    """Return the stored postures fitted to each (object, grasp) pair (read once)."""
    return load_held_postures()


def held_posture(grasp_id: int, object_id: str) -> HeldPosture | None:
    """Given a grasp id and an object id, return the pair's fitted posture, if it has one."""
    return default_held_postures().get((object_id, grasp_id))


def holding_joints(grasp_id: int, object_id: str | None) -> JointConfig:
    """Given a grasp and the object it holds (or None), return a copy of the joints to show.

    They are the pair's fitted posture, else the grasp's taxonomy posture."""
    held = None if object_id is None else held_posture(grasp_id, object_id)
    return dict(held.joints) if held is not None else posture(grasp_id)


def grasp_posture(grasp_id: int) -> Posture:
    """Given a grasp id 1..33, return its stored Posture record."""
    return default_postures().grasps[grasp_id]


def posture(grasp_id: int) -> JointConfig:
    """Given a grasp id 1..33, return a copy of its joint angles in radians."""
    return dict(grasp_posture(grasp_id).joints)


def open_posture() -> JointConfig:
    """Return a copy of the open rest posture's joint angles in radians."""
    return dict(default_postures().open.joints)


def hand_object(object_id: str) -> HandObject:
    """Given an object id such as 'pen', return its primitives."""
    return default_objects()[object_id]


def interpolate(a: Mapping[str, float], b: Mapping[str, float], t: float) -> JointConfig:
    """Given two configurations on the same joints and t in [0, 1], return (1-t)a + tb."""
    if a.keys() != b.keys():
        raise ValueError("configurations name different joints")
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"t must be in [0, 1], got {t}")
    return {name: a[name] + t * (b[name] - a[name]) for name in a}


def sequence_frames(grasp_ids: Sequence[int], steps_per_transition: int) -> list[JointConfig]:
    """Given a grasp sequence, return its frames: the first posture, then `steps` per move.

    The result has 1 + (len(grasp_ids) - 1) * steps_per_transition frames (none if empty).
    """
    if steps_per_transition < 1:
        raise ValueError("steps_per_transition must be at least 1")
    if not grasp_ids:
        return []
    frames = [posture(grasp_ids[0])]
    for previous, following in pairwise(grasp_ids):
        a, b = posture(previous), posture(following)
        frames.extend(
            interpolate(a, b, k / steps_per_transition) for k in range(1, steps_per_transition + 1)
        )
    return frames
