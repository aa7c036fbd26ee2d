from __future__ import annotations

import io

import yourdfpy

from app.viewer.hand_model import URDF_PATH, hand_urdf
from app.viewer.postures import JOINT_NAMES

EXPECTED_JOINTS = {
    "WRJ2",
    "WRJ1",
    "FFJ4",
    "FFJ3",
    "FFJ2",
    "FFJ1",
    "MFJ4",
    "MFJ3",
    "MFJ2",
    "MFJ1",
    "RFJ4",
    "RFJ3",
    "RFJ2",
    "RFJ1",
    "LFJ5",
    "LFJ4",
    "LFJ3",
    "LFJ2",
    "LFJ1",
    "THJ5",
    "THJ4",
    "THJ3",
    "THJ2",
    "THJ1",
}


def test_stored_urdf_equals_generated() -> None:
    assert URDF_PATH.read_text(encoding="utf-8") == hand_urdf()


def test_urdf_loads_with_24_named_revolute_joints() -> None:
    urdf = yourdfpy.URDF.load(str(URDF_PATH))
    assert set(urdf.actuated_joint_names) == EXPECTED_JOINTS
    assert len(urdf.actuated_joint_names) == 24
    assert all(urdf.joint_map[name].type == "revolute" for name in EXPECTED_JOINTS)
    assert set(JOINT_NAMES) == EXPECTED_JOINTS


def test_urdf_uses_only_primitives_with_colours() -> None:
    urdf = yourdfpy.URDF.load(io.StringIO(hand_urdf()))
    visuals = [visual for link in urdf.robot.links for visual in link.visuals]
    assert len(visuals) > 40
    for visual in visuals:
        assert visual.geometry.mesh is None
        assert visual.material is not None and visual.material.name in {
            material.name for material in urdf.robot.materials
        }
    assert len({visual.name for visual in visuals}) == len(visuals)


def test_fingertips_are_a_hand_length_from_the_wrist() -> None:
    urdf = yourdfpy.URDF.load(str(URDF_PATH))
    for tip in ("fftip", "mftip", "rftip", "lftip"):
        length = urdf.get_transform(tip, "palm")[2, 3]
        assert 0.17 < length < 0.21
