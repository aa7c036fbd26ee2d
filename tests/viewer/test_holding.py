"""The holding check (app/viewer/holding.py), and the taxonomy postures the fits start from.

The check is what tests/viewer/test_held_postures.py applies to every allowed pair; here it is
shown to tell holding from not holding on cases whose answer is plain.
"""

from __future__ import annotations

import numpy as np
import pytest
from viser import transforms as vtf

from app.seed import load_seed
from app.viewer.holding import (
    ALONG_ANGLE,
    GraspContacts,
    along_angle,
    check_holding,
    default_hand_shapes,
    grasp_contacts,
    hand_poses,
    hidden_share,
    vf3_digits,
)
from app.viewer.kinematics import link_samples, link_signed_distance, posed_points
from app.viewer.placement import PALM_FRAME, grasp_object_pose, load_hand
from app.viewer.postures import (
    GRASP_IDS,
    Grip,
    HandObject,
    Primitive,
    grasp_posture,
    hand_object,
    holding_joints,
    open_posture,
)

URDF = load_hand()
GRASPS = {grasp.id: grasp for grasp in load_seed().grasps}
SHAPES = default_hand_shapes()


def _ball(radius: float) -> HandObject:
    return HandObject("ball", "Ball", (Primitive("sphere", (0, 0, 0), (0.0, 0.0, 0.0),
                                                 radius=radius),))


@pytest.mark.parametrize(("field", "digits"), [
    ("2-5", set()), ("2-5 (1)", {1}), ("2-5 ((1))", {1}), ("3-5 (2)", {2})])
def test_vf3_digits_are_those_in_parentheses(field: str, digits: set[int]) -> None:
    assert vf3_digits(field) == digits


def test_grasp_contacts_follow_grasps_csv() -> None:
    hook = grasp_contacts(GRASPS[15])
    assert hook == GraspContacts(frozenset({"ff", "mf", "rf", "lf"}), frozenset(), False, None)
    adduction = grasp_contacts(GRASPS[23])  # between index and middle finger, thumb off
    assert adduction.required == {"ff", "mf"} and not adduction.palm
    extension = grasp_contacts(GRASPS[17])  # the index lies along the object, touching it
    assert extension.required == {"th", "ff", "mf", "rf", "lf"} and extension.along == "ff"
    assert grasp_contacts(GRASPS[1]).palm


def test_an_open_hand_with_a_ball_before_it_does_not_hold_it() -> None:
    centre = np.array([0.0, -0.08, 0.09])  # in front of the palm, touching nothing
    check = check_holding(SHAPES, grasp_contacts(GRASPS[11]), open_posture(), _ball(0.033),
                          np.eye(3), centre)
    assert not check.passed
    assert any(failure.startswith("ff") and "off" in failure for failure in check.failures)
    assert any(failure.startswith("palm") for failure in check.failures)


def test_a_ball_through_the_palm_is_too_deep() -> None:
    check = check_holding(SHAPES, grasp_contacts(GRASPS[11]), open_posture(), _ball(0.033),
                          np.eye(3), np.array([0.0, 0.0, 0.06]))
    assert check.deepest < -0.02
    assert any("deep" in failure for failure in check.failures)


def test_a_large_object_before_the_camera_hides_the_hand() -> None:
    world = hand_poses(SHAPES, open_posture())
    middle = world[SHAPES.tree.index(PALM_FRAME)][:3, 3] + np.array([0.0, 0.0, 0.08])
    towards = np.array([0.6, -0.72, 0.3]) / np.linalg.norm([0.6, -0.72, 0.3])
    big, small = _ball(0.2), _ball(0.005)
    assert hidden_share(SHAPES, world, big, np.eye(3), middle + 0.3 * towards) > 0.95
    assert hidden_share(SHAPES, world, small, np.eye(3), middle + 0.3 * towards) < 0.05


def test_each_posture_holds_an_object_its_grasp_is_possible_on() -> None:
    objects = {obj.id: obj for obj in load_seed().objects}
    for grasp_id in GRASP_IDS:
        holds = grasp_posture(grasp_id).holds
        assert holds in objects, grasp_id
        assert grasp_id not in objects[holds].infeasible_grasps, (grasp_id, holds)


def test_palm_contact_is_the_seed_grasps() -> None:
    assert {g: grasp_posture(g).palm_contact for g in GRASP_IDS} == {
        g: grasp.palm_contact for g, grasp in GRASPS.items()}


@pytest.mark.parametrize("grasp_id", [None, *GRASP_IDS])
def test_hand_sits_on_the_forearm_without_a_gap(grasp_id: int | None) -> None:
    joints = open_posture() if grasp_id is None else grasp_posture(grasp_id).joints
    poses = hand_poses(SHAPES, joints)
    tree = SHAPES.tree
    for lower, upper in (("forearm", "wrist"), ("wrist", PALM_FRAME)):
        samples = link_samples(URDF, (upper,))
        points = posed_points(samples, poses[[tree.index(upper)]])
        gap = link_signed_distance(URDF, lower, poses[tree.index(lower)], points) - samples.radii
        assert gap.min() <= 0.0, (lower, upper, gap.min())


def test_the_digits_must_touch_the_part_the_grasp_holds() -> None:
    power_sphere = grasp_contacts(GRASPS[11])
    joints, pose = holding_joints(11, "ball"), grasp_object_pose(URDF, 11, "ball")
    ball = hand_object("ball").parts[0]
    far = Primitive("sphere", (0, 0, 0), (0.0, 0.2, 0.0), radius=0.005)
    grips = (Grip("ball", (0,), (0.0, 0.0, 0.0)), Grip("far", (1,), (0.0, 0.2, 0.0)))
    two = HandObject("two", "Two", (ball, far), grips=grips)
    by_ball = check_holding(SHAPES, power_sphere, joints, two.holding("ball"), pose.rotation,
                            pose.position)
    by_far = check_holding(SHAPES, power_sphere, joints, two.holding("far"), pose.rotation,
                           pose.position)
    assert by_ball.passed, by_ball.failures
    assert not by_far.passed
    assert {failure.split()[0] for failure in by_far.failures} >= {"th", "ff", "mf", "palm"}


def test_the_index_of_an_index_finger_extension_lies_along_the_handle() -> None:
    extension = grasp_contacts(GRASPS[17])
    for object_id in ("pen", "ladle"):
        pose = grasp_object_pose(URDF, 17, object_id)
        poses = hand_poses(SHAPES, holding_joints(17, object_id))
        in_palm = np.linalg.inv(poses[SHAPES.tree.index(PALM_FRAME)]) @ poses
        assert along_angle(SHAPES, in_palm, "ff", pose.rotation) <= ALONG_ANGLE
        across = pose.rotation @ vtf.SO3.from_y_radians(np.pi / 2).as_matrix()
        check = check_holding(SHAPES, extension, holding_joints(17, object_id),
                              hand_object(object_id), across, pose.position)
        assert any("long axis" in failure for failure in check.failures)
