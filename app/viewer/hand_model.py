"""Generate the project's anthropomorphic hand URDF from a table of dimensions.

The hand is a Shadow-like right hand built only from box, sphere and cylinder primitives:
forearm stub, wrist (WRJ2 radial/ulnar deviation, WRJ1 flexion/extension), palm, four
fingers FF/MF/RF/LF with J4 (abduction), J3 (MCP flexion), J2 (PIP), J1 (DIP), a little
finger metacarpal (LFJ5) and a thumb THJ5..THJ1: 24 revolute joints.

Frames follow sr_description: in the palm frame z points along the fingers, x towards the
thumb/index side and -y out of the palm (the palmar side), so positive flexion about +x curls
a finger towards -y. Link lengths, joint origins and limits are approximate values after the
Shadow Robot Company's published Dexterous Hand specifications and the sr_description
kinematics; the forearm is shortened to a stub and the abduction signs are chosen so that a
positive J4 spreads a finger (the index and middle finger towards the thumb side).

`inhand viewer urdf` rewrites seed_data/hand/inhand_hand.urdf.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from app.resources import SEED_DIR

Vec3 = tuple[float, float, float]

URDF_PATH = SEED_DIR / "hand" / "inhand_hand.urdf"

MATERIALS: dict[str, tuple[float, float, float, float]] = {
    "forearm": (0.30, 0.33, 0.38, 1.0),
    "wrist": (0.50, 0.53, 0.58, 1.0),
    "skin": (0.91, 0.74, 0.62, 1.0),
    "knuckle": (0.82, 0.63, 0.52, 1.0),
    "fingertip": (0.96, 0.62, 0.58, 1.0),
}

_X_CYLINDER: Vec3 = (0.0, math.pi / 2, 0.0)  # rotates a cylinder's z axis onto x


@dataclass(frozen=True)
class Limit:
    """Lower and upper position limit of a revolute joint, in degrees."""

    lower: float
    upper: float


@dataclass(frozen=True)
class Finger:
    """Dimensions of one finger FF/MF/RF/LF: knuckle origin, phalanx lengths and radii."""

    prefix: str
    knuckle_xyz: Vec3
    spread_axis: Vec3
    lengths: Vec3
    radii: Vec3


@dataclass(frozen=True)
class HandDimensions:
    """The table a hand URDF is generated from: lengths in metres, limits in degrees."""

    forearm_length: float
    forearm_radius: float
    wrist_xyz: Vec3
    palm_xyz: Vec3
    palm_size: Vec3
    palm_center: Vec3
    palm_pad_xyz: Vec3
    fingers: tuple[Finger, ...]
    lf_metacarpal_xyz: Vec3
    lf_metacarpal_axis: Vec3
    lf_metacarpal_length: float
    thumb_base_xyz: Vec3
    thumb_base_rpy: Vec3
    thumb_lengths: Vec3
    thumb_radii: Vec3
    limits: dict[str, Limit]


SHADOW_LIKE = HandDimensions(
    forearm_length=0.12,
    forearm_radius=0.032,
    wrist_xyz=(0.0, -0.010, 0.13),
    palm_xyz=(0.0, 0.0, 0.018),  # the palm's base cylinder rests on the wrist (no gap)
    palm_size=(0.064, 0.024, 0.086),
    palm_center=(0.0105, 0.0, 0.052),
    palm_pad_xyz=(0.005, -0.013, 0.065),
    fingers=(
        Finger(
            "ff",
            (0.033, 0.0, 0.095),
            (0.0, 1.0, 0.0),
            (0.045, 0.025, 0.026),
            (0.0095, 0.009, 0.0085),
        ),
        Finger(
            "mf",
            (0.011, 0.0, 0.099),
            (0.0, 1.0, 0.0),
            (0.045, 0.025, 0.026),
            (0.0095, 0.009, 0.0085),
        ),
        Finger(
            "rf",
            (-0.011, 0.0, 0.095),
            (0.0, -1.0, 0.0),
            (0.045, 0.025, 0.026),
            (0.0095, 0.009, 0.0085),
        ),
        Finger(
            "lf",
            (0.0, 0.0, 0.06579),
            (0.0, -1.0, 0.0),
            (0.045, 0.025, 0.026),
            (0.009, 0.0085, 0.008),
        ),
    ),
    lf_metacarpal_xyz=(-0.033, 0.0, 0.02071),
    lf_metacarpal_axis=(0.573576, 0.0, 0.819152),
    lf_metacarpal_length=0.06579,
    thumb_base_xyz=(0.034, -0.0085, 0.029),
    thumb_base_rpy=(0.0, math.pi / 4, 0.0),
    thumb_lengths=(0.038, 0.032, 0.0275),
    thumb_radii=(0.011, 0.0105, 0.0095),
    limits={
        "WRJ2": Limit(-30.0, 10.0),
        "WRJ1": Limit(-40.0, 28.0),
        "J4": Limit(-20.0, 20.0),
        "J3": Limit(-15.0, 90.0),
        "J2": Limit(0.0, 90.0),
        "J1": Limit(0.0, 90.0),
        "LFJ5": Limit(0.0, 45.0),
        "THJ5": Limit(-60.0, 60.0),
        "THJ4": Limit(0.0, 70.0),
        "THJ3": Limit(-12.0, 12.0),
        "THJ2": Limit(-40.0, 40.0),
        "THJ1": Limit(-15.0, 90.0),
    },
)


def _fmt(*values: float) -> str:
    """Given numbers, return them space-separated with at most six decimals."""
    out = []
    for value in values:
        text = f"{value:.6f}".rstrip("0").rstrip(".")
        out.append("0" if text in ("-0", "") else text)
    return " ".join(out)


class _UrdfWriter:
    """Accumulates links and joints of one robot element."""

    def __init__(self, name: str) -> None:
        self.robot = ET.Element("robot", name=name)
        for material, rgba in MATERIALS.items():
            ET.SubElement(
                ET.SubElement(self.robot, "material", name=material), "color", rgba=_fmt(*rgba)
            )

    def link(self, name: str) -> ET.Element:
        """Add an empty link and return it."""
        return ET.SubElement(self.robot, "link", name=name)

    def visual(
        self,
        link: ET.Element,
        shape: str,
        material: str,
        *,
        xyz: Vec3 = (0, 0, 0),
        rpy: Vec3 = (0, 0, 0),
        **size: str,
    ) -> None:
        """Add a uniquely named primitive visual (box/sphere/cylinder) to a link."""
        index = len(link.findall("visual"))
        visual = ET.SubElement(link, "visual", name=f"{link.get('name')}_{shape}{index}")
        ET.SubElement(visual, "origin", xyz=_fmt(*xyz), rpy=_fmt(*rpy))
        ET.SubElement(ET.SubElement(visual, "geometry"), shape, **size)
        ET.SubElement(visual, "material", name=material)

    def joint(
        self,
        name: str,
        parent: str,
        child: str,
        xyz: Vec3,
        *,
        rpy: Vec3 = (0, 0, 0),
        axis: Vec3 | None = None,
        limit: Limit | None = None,
    ) -> None:
        """Add a revolute joint (given axis and limit) or a fixed joint."""
        joint = ET.SubElement(
            self.robot, "joint", name=name, type="fixed" if axis is None else "revolute"
        )
        ET.SubElement(joint, "origin", xyz=_fmt(*xyz), rpy=_fmt(*rpy))
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        if axis is not None and limit is not None:
            ET.SubElement(joint, "axis", xyz=_fmt(*axis))
            # Rounded outwards so that a posture at a limit in degrees stays within it.
            lower = math.floor(math.radians(limit.lower) * 1e6) / 1e6
            upper = math.ceil(math.radians(limit.upper) * 1e6) / 1e6
            ET.SubElement(
                joint, "limit", lower=_fmt(lower), upper=_fmt(upper), effort="10", velocity="2"
            )

    def phalanx(self, name: str, length: float, radius: float, *, tip: bool) -> ET.Element:
        """Add a capsule-like phalanx along z: a cylinder and a sphere at its far end."""
        link = self.link(name)
        body = length - radius if tip else length
        self.visual(
            link, "cylinder", "skin", xyz=(0, 0, body / 2), radius=_fmt(radius), length=_fmt(body)
        )
        self.visual(
            link, "sphere", "fingertip" if tip else "knuckle", xyz=(0, 0, body), radius=_fmt(radius)
        )
        return link


def _forearm_and_wrist(w: _UrdfWriter, dims: HandDimensions) -> None:
    """Add the forearm stub and the wrist link on WRJ2 (radial/ulnar deviation)."""
    forearm = w.link("forearm")
    w.visual(
        forearm,
        "cylinder",
        "forearm",
        xyz=(0, 0, dims.forearm_length / 2),
        radius=_fmt(dims.forearm_radius),
        length=_fmt(dims.forearm_length),
    )
    wrist = w.link("wrist")
    w.visual(wrist, "cylinder", "wrist", rpy=_X_CYLINDER, radius="0.016", length="0.05")
    w.visual(wrist, "box", "wrist", xyz=(0, 0, -0.008), size="0.05 0.03 0.016")
    w.joint("WRJ2", "forearm", "wrist", dims.wrist_xyz, axis=(0, 1, 0), limit=dims.limits["WRJ2"])


def _palm(w: _UrdfWriter, dims: HandDimensions) -> None:
    """Add the palm on WRJ1 (flexion/extension) and the palm pad frame on its palmar face."""
    palm = w.link("palm")
    w.visual(palm, "box", "skin", xyz=dims.palm_center, size=_fmt(*dims.palm_size))
    w.visual(
        palm, "cylinder", "skin", xyz=(0, 0, 0.009), rpy=_X_CYLINDER, radius="0.012", length="0.07"
    )
    w.visual(palm, "sphere", "skin", xyz=(0.024, -0.009, 0.032), radius="0.017")
    w.joint("WRJ1", "wrist", "palm", dims.palm_xyz, axis=(1, 0, 0), limit=dims.limits["WRJ1"])
    w.link("palmpad")
    w.joint("palmpad_fixed", "palm", "palmpad", dims.palm_pad_xyz)


def _little_finger_metacarpal(w: _UrdfWriter, dims: HandDimensions) -> str:
    """Add the little finger's metacarpal on LFJ5 (cupping the palm) and return its name."""
    metacarpal = w.link("lfmetacarpal")
    w.visual(
        metacarpal,
        "box",
        "skin",
        xyz=(0, 0, dims.lf_metacarpal_length / 2),
        size=_fmt(0.021, dims.palm_size[1], dims.lf_metacarpal_length),
    )
    w.joint(
        "LFJ5",
        "palm",
        "lfmetacarpal",
        dims.lf_metacarpal_xyz,
        axis=dims.lf_metacarpal_axis,
        limit=dims.limits["LFJ5"],
    )
    return "lfmetacarpal"


def _finger(w: _UrdfWriter, finger: Finger, parent: str, limits: dict[str, Limit]) -> None:
    """Add one finger on `parent`: knuckle on J4, phalanges on J3, J2, J1, and its tip frame."""
    p, upper = finger.prefix, finger.prefix.upper()
    knuckle = w.link(f"{p}knuckle")
    w.visual(knuckle, "sphere", "knuckle", radius=_fmt(finger.radii[0] * 1.1))
    w.joint(
        f"{upper}J4",
        parent,
        f"{p}knuckle",
        finger.knuckle_xyz,
        axis=finger.spread_axis,
        limit=limits["J4"],
    )
    parent = f"{p}knuckle"
    origin: Vec3 = (0.0, 0.0, 0.0)
    for segment, joint, length, radius in zip(
        ("proximal", "middle", "distal"), ("J3", "J2", "J1"), finger.lengths, finger.radii,
        strict=True,
    ):
        w.phalanx(f"{p}{segment}", length, radius, tip=segment == "distal")
        w.joint(f"{upper}{joint}", parent, f"{p}{segment}", origin, axis=(1, 0, 0),
                limit=limits[joint])
        parent, origin = f"{p}{segment}", (0.0, 0.0, length)
    w.link(f"{p}tip")
    w.joint(f"{p}tip_fixed", parent, f"{p}tip", origin)


def _thumb(w: _UrdfWriter, dims: HandDimensions) -> None:
    """Add the thumb's links on its five joints, and its tip frame.

    Base on THJ5, proximal on THJ4, hub on THJ3, middle on THJ2, distal on THJ1."""
    limits = dims.limits
    thbase = w.link("thbase")
    w.visual(thbase, "sphere", "knuckle", radius=_fmt(dims.thumb_radii[0] * 1.15))
    w.joint(
        "THJ5",
        "palm",
        "thbase",
        dims.thumb_base_xyz,
        rpy=dims.thumb_base_rpy,
        axis=(0, 0, -1),
        limit=limits["THJ5"],
    )
    proximal_length, middle_length, distal_length = dims.thumb_lengths
    proximal_radius, middle_radius, distal_radius = dims.thumb_radii
    w.phalanx("thproximal", proximal_length, proximal_radius, tip=False)
    w.joint("THJ4", "thbase", "thproximal", (0, 0, 0), axis=(1, 0, 0), limit=limits["THJ4"])
    w.link("thhub")
    w.joint(
        "THJ3", "thproximal", "thhub", (0, 0, proximal_length), axis=(1, 0, 0), limit=limits["THJ3"]
    )
    w.phalanx("thmiddle", middle_length, middle_radius, tip=False)
    w.joint("THJ2", "thhub", "thmiddle", (0, 0, 0), axis=(0, -1, 0), limit=limits["THJ2"])
    w.phalanx("thdistal", distal_length, distal_radius, tip=True)
    w.joint(
        "THJ1", "thmiddle", "thdistal", (0, 0, middle_length), axis=(0, -1, 0), limit=limits["THJ1"]
    )
    w.link("thtip")
    w.joint("thtip_fixed", "thdistal", "thtip", (0, 0, distal_length))


def hand_urdf(dims: HandDimensions = SHADOW_LIKE) -> str:
    """Given a dimension table, return the hand's URDF XML text."""
    w = _UrdfWriter("inhand_hand")
    _forearm_and_wrist(w, dims)
    _palm(w, dims)
    for finger in dims.fingers:
        parent = _little_finger_metacarpal(w, dims) if finger.prefix == "lf" else "palm"
        _finger(w, finger, parent, dims.limits)
    _thumb(w, dims)
    ET.indent(w.robot, space="  ")
    header = ET.Comment(
        " Generated by `inhand viewer urdf`; do not edit by hand. "
        "A Shadow-like right hand from box/sphere/cylinder primitives, 24 revolute joints. "
        "Lengths (m) and limits (rad) are APPROXIMATE, after the Shadow Robot Company's "
        "published Dexterous Hand specifications and the sr_description kinematics. "
    )
    return (
        '<?xml version="1.0"?>\n'
        + ET.tostring(header, encoding="unicode")
        + "\n"
        + ET.tostring(w.robot, encoding="unicode")
        + "\n"
    )


def write_urdf(path: Path = URDF_PATH, dims: HandDimensions = SHADOW_LIKE) -> Path:
    """Given a path, write the hand's URDF there and return the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(hand_urdf(dims), encoding="utf-8")
    return path
