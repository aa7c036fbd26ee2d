"""Each posture holds the object it is shaped around (issue 10, section 4).

By forward kinematics of the URDF and the placement rule: every digit of the grasp's virtual
fingers (the palm for the palm pad) touches the object, no link of the hand passes into it,
it does not pass through the palm, and the hand sits on the forearm without a gap.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.seed import load_seed
from app.viewer.kinematics import (
    joint_angles,
    kinematic_tree,
    link_distances,
    link_samples,
    link_signed_distance,
    link_transforms,
    object_signed_distance,
    posed_points,
    relative_transforms,
)
from app.viewer.placement import PALM_FRAME, grasp_object_pose, load_hand
from app.viewer.postures import GRASP_IDS, Posture, grasp_posture, hand_object, open_posture

# Skin gives by a few millimetres and the hand is drawn from coarse primitives: a digit within
# CONTACT_GAP of the object touches it, and a link may press SKIN_DEPTH into it.
CONTACT_GAP = 0.003  # m
SKIN_DEPTH = 0.003  # m
DIGITS = ("ff", "mf", "rf", "lf", "th")

URDF = load_hand()
TREE = kinematic_tree(URDF)
SAMPLES = link_samples(URDF, TREE.links)
PALM = TREE.index(PALM_FRAME)


def _digit(frame: str) -> str:
    """Given a virtual-finger frame, return its digit prefix, or 'palm' for the palm pad."""
    return frame[:2] if frame[:2] in DIGITS else PALM_FRAME


def _digit_links(digit: str) -> list[int]:
    """Given a digit prefix or 'palm', return the indices of the links that make it up."""
    if digit == PALM_FRAME:
        return [PALM]
    return [index for index, link in enumerate(TREE.links) if link.startswith(digit)]


def _link_distances(grasp_id: int) -> np.ndarray:
    """Given a grasp, return each link's signed distance (m) to the object it holds."""
    grasp = grasp_posture(grasp_id)
    assert grasp.holds is not None
    obj, pose = hand_object(grasp.holds), grasp_object_pose(URDF, grasp_id, grasp.holds)
    poses = relative_transforms(link_transforms(TREE, joint_angles(TREE, [grasp.joints])), PALM)
    points = posed_points(SAMPLES, poses[0])
    return link_distances(
        SAMPLES, len(TREE.links), object_signed_distance(obj, pose.rotation, pose.position, points)
    )


def _virtual_finger_digits(grasp: Posture) -> list[str]:
    return sorted({_digit(frame) for frame in grasp.vf1 + grasp.vf2})


def test_each_posture_holds_an_object_its_grasp_is_possible_on() -> None:
    objects = {obj.id: obj for obj in load_seed().objects}
    for grasp_id in GRASP_IDS:
        holds = grasp_posture(grasp_id).holds
        assert holds in objects, grasp_id
        assert grasp_id not in objects[holds].infeasible_grasps, (grasp_id, holds)


def test_palm_contact_is_the_seed_grasps() -> None:
    seed = {grasp.id: grasp.palm_contact for grasp in load_seed().grasps}
    assert {g: grasp_posture(g).palm_contact for g in GRASP_IDS} == seed


@pytest.mark.parametrize("grasp_id", GRASP_IDS)
def test_virtual_fingers_touch_the_object(grasp_id: int) -> None:
    distances = _link_distances(grasp_id)
    for digit in _virtual_finger_digits(grasp_posture(grasp_id)):
        nearest = min(distances[index] for index in _digit_links(digit))
        assert -SKIN_DEPTH <= nearest <= CONTACT_GAP, (digit, round(1000 * nearest, 1))


@pytest.mark.parametrize("grasp_id", GRASP_IDS)
def test_no_link_passes_into_the_object(grasp_id: int) -> None:
    distances = _link_distances(grasp_id)
    deepest = int(np.argmin(distances))
    assert distances[deepest] >= -SKIN_DEPTH, (TREE.links[deepest], distances[deepest])


@pytest.mark.parametrize("grasp_id", GRASP_IDS)
def test_object_rests_on_the_palm_only_in_palm_grasps(grasp_id: int) -> None:
    palm = _link_distances(grasp_id)[PALM]
    assert palm >= -SKIN_DEPTH
    if grasp_posture(grasp_id).palm_contact:
        assert palm <= CONTACT_GAP


@pytest.mark.parametrize("grasp_id", [None, *GRASP_IDS])
def test_hand_sits_on_the_forearm_without_a_gap(grasp_id: int | None) -> None:
    joints = open_posture() if grasp_id is None else grasp_posture(grasp_id).joints
    poses = link_transforms(TREE, joint_angles(TREE, [joints]))[0]
    for lower, upper in (("forearm", "wrist"), ("wrist", PALM_FRAME)):
        samples = link_samples(URDF, (upper,))
        points = posed_points(samples, poses[[TREE.index(upper)]])
        gap = link_signed_distance(URDF, lower, poses[TREE.index(lower)], points) - samples.radii
        assert gap.min() <= 0.0, (lower, upper, gap.min())
