from __future__ import annotations

import numpy as np
import pytest
import yourdfpy

from app.viewer.placement import (
    frame_positions,
    grasp_object_pose,
    interpolate_pose,
    load_hand,
    object_pose,
    sequence_object_poses,
)
from app.viewer.postures import (
    GRASP_IDS,
    default_objects,
    grasp_posture,
    hand_object,
    held_posture,
)


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return load_hand()


def test_poses_are_rotations_for_every_grasp_and_object(urdf: yourdfpy.URDF) -> None:
    for grasp_id in GRASP_IDS:
        for key in default_objects():
            pose = grasp_object_pose(urdf, grasp_id, key)
            np.testing.assert_allclose(pose.rotation @ pose.rotation.T, np.eye(3), atol=1e-9)
            assert np.linalg.det(pose.rotation) == pytest.approx(1.0)
            assert np.linalg.norm(pose.position) < 0.3


def test_pinched_pen_sits_between_thumb_and_index(urdf: yourdfpy.URDF) -> None:
    grasp = grasp_posture(24)
    thumb, index = frame_positions(urdf, grasp.joints, ["thtip", "fftip"])
    pose = object_pose(urdf, grasp, hand_object("pen"))
    np.testing.assert_allclose(pose.position, (thumb + index) / 2, atol=1e-9)
    opposition = (index - thumb) / np.linalg.norm(index - thumb)
    np.testing.assert_allclose(pose.rotation[:, 0], opposition, atol=1e-9)


def test_a_pair_with_a_fitted_posture_takes_its_stored_pose(urdf: yourdfpy.URDF) -> None:
    fitted = held_posture(24, "pen")
    assert fitted is not None
    np.testing.assert_allclose(grasp_object_pose(urdf, 24, "pen").position, fitted.position)
    assert held_posture(24, "ball") is None  # the ball rules the tip pinch out: by the rule
    rule = object_pose(urdf, grasp_posture(24), hand_object("ball"))
    np.testing.assert_allclose(grasp_object_pose(urdf, 24, "ball").position, rule.position)


def test_large_object_is_pushed_out_of_a_pinch(urdf: yourdfpy.URDF) -> None:
    grasp = grasp_posture(24)
    thumb, index = frame_positions(urdf, grasp.joints, ["thtip", "fftip"])
    ball = grasp_object_pose(urdf, 24, "ball").position
    radius = default_objects()["ball"].parts[0].radius
    assert np.linalg.norm(ball - (thumb + index) / 2) == pytest.approx(
        radius - np.linalg.norm(index - thumb) / 2
    )


def test_interpolate_pose_endpoints(urdf: yourdfpy.URDF) -> None:
    a, b = grasp_object_pose(urdf, 1, "bottle"), grasp_object_pose(urdf, 24, "bottle")
    start, end = interpolate_pose(a, b, 0.0), interpolate_pose(a, b, 1.0)
    np.testing.assert_allclose(start.rotation, a.rotation, atol=1e-9)
    np.testing.assert_allclose(end.rotation, b.rotation, atol=1e-9)
    np.testing.assert_allclose(end.position, b.position, atol=1e-12)


def test_sequence_object_poses_matches_frames(urdf: yourdfpy.URDF) -> None:
    poses = sequence_object_poses(urdf, [22, 9, 29], "pen", 5)
    assert len(poses) == 11
    np.testing.assert_allclose(poses[5].position, grasp_object_pose(urdf, 9, "pen").position)
    assert sequence_object_poses(urdf, [], "pen", 5) == []
