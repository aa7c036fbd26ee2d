"""Camera framing: every point lands inside the image, from any direction, for any lens."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from app.viewer.framing import VIEW_DIRECTIONS, CameraView, box_corners, frame_points
from app.viewer.kinematics import link_samples, posed_points
from app.viewer.placement import load_hand
from app.viewer.postures import default_held_postures
from app.viewer.scene import UNFRAMED_LINKS, held_outline

coordinates = st.floats(-0.5, 0.5)
clouds = arrays(float, st.tuples(st.integers(1, 30), st.just(3)), elements=coordinates)
directions = arrays(float, 3, elements=st.floats(-1.0, 1.0)).filter(
    lambda v: np.linalg.norm(v) > 0.1 and abs(v[2]) < 0.99 * np.linalg.norm(v))


def _image_coordinates(point: np.ndarray, position: np.ndarray,
                       look_at: np.ndarray) -> tuple[float, float, float]:
    """Reference pinhole camera with the world's z up in the image: (x / z, y / z, z)."""
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offset = point - position
    depth = float(offset @ forward)
    return float(offset @ right) / depth, float(offset @ up) / depth, depth


@given(clouds, directions, st.floats(0.3, 2.0), st.floats(0.5, 2.5), st.floats(0.0, 0.05))
def test_every_point_is_in_the_image_and_one_at_its_edge(
    cloud: np.ndarray, direction: np.ndarray, fov: float, aspect: float, padding: float,
) -> None:
    margin = 1.1
    pose = frame_points(cloud, direction, vertical_fov=fov, aspect=aspect, padding=padding,
                        margin=margin)
    limit_x, limit_y = math.tan(fov / 2) * aspect, math.tan(fov / 2)
    reach = 0.0  # how far out the farthest point lands, as a share of the image's half size
    for point in cloud:
        x, y, depth = _image_coordinates(point, pose.position, pose.look_at)
        assert depth > 0
        assert abs(x) <= limit_x / margin + 1e-9 and abs(y) <= limit_y / margin + 1e-9
        reach = max(reach, abs(x) / limit_x, abs(y) / limit_y)
    towards = (pose.position - pose.look_at) / np.linalg.norm(pose.position - pose.look_at)
    np.testing.assert_allclose(towards, direction / np.linalg.norm(direction), atol=1e-9)
    lateral = cloud - pose.look_at - np.outer((cloud - pose.look_at) @ towards, towards)
    if padding == 0 and np.linalg.norm(lateral, axis=1).max() > 0.01:  # the frame is tight
        assert reach == pytest.approx(1 / margin, rel=1e-6)


def test_a_flat_square_seen_through_a_square_right_angle_lens() -> None:
    square = np.array([[x, 0.0, z] for x in (-1, 1) for z in (-1, 1)]) + 2.0
    pose = frame_points(square, (0, -1, 0), vertical_fov=math.pi / 2, aspect=1.0, margin=1.0)
    np.testing.assert_allclose(pose.look_at, [2, 2, 2])
    np.testing.assert_allclose(pose.position, [2, 1, 2])  # tan 45 deg = 1: 1 m from the square


def test_a_wide_image_is_limited_by_its_height_a_tall_one_by_its_width() -> None:
    points = [[0.0, 0, -1], [0, 0, 1], [0, 0.5, 0], [0, -0.5, 0]]
    wide = frame_points(points, (1, 0, 0), vertical_fov=1.0, aspect=2.0, margin=1.0)
    tall = frame_points(points, (1, 0, 0), vertical_fov=1.0, aspect=0.25, margin=1.0)
    assert wide.position[0] == pytest.approx(1 / math.tan(0.5))
    assert tall.position[0] == pytest.approx(0.5 / (0.25 * math.tan(0.5)))


def test_box_corners_are_rotated_and_moved() -> None:
    quarter_turn_about_z = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    corners = box_corners([[1.0, 0, 0]], [[0.5, 0.1, 0.2]], quarter_turn_about_z, [0, 0, 10])
    assert corners.shape == (8, 3)
    np.testing.assert_allclose(corners.min(axis=0), [-0.1, 0.5, 9.8])
    np.testing.assert_allclose(corners.max(axis=0), [0.1, 1.5, 10.2])


def test_bad_points_are_refused() -> None:
    with pytest.raises(ValueError, match="points"):
        frame_points(np.zeros((0, 3)), (1, 0, 0), vertical_fov=1.0, aspect=1.0)
    assert set(VIEW_DIRECTIONS) == {"reset", "palm", "side", "top"}


def _outside(points: np.ndarray, radii: np.ndarray, pose, fov: float, aspect: float,
             share: float) -> int:
    """Count the points whose sphere reaches beyond `share` of the image's half size."""
    forward = (pose.look_at - pose.position) / np.linalg.norm(pose.look_at - pose.position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rim = np.concatenate([points + sign * radii[:, None] * axis
                          for axis in (right, up) for sign in (1.0, -1.0)])
    offset = rim - pose.position
    depth = offset @ forward
    x, y = offset @ right / depth, offset @ up / depth
    limit_x, limit_y = math.tan(fov / 2) * aspect * share, math.tan(fov / 2) * share
    return int(np.sum((depth <= 0) | (np.abs(x) > limit_x) | (np.abs(y) > limit_y)))


PEN_GRASPS = sorted(grasp for obj, grasp in default_held_postures() if obj == "pen")


@pytest.mark.parametrize("view", list(VIEW_DIRECTIONS))
def test_each_view_shows_the_whole_hand_and_the_pen_it_holds(view: CameraView) -> None:
    urdf = load_hand()
    links = [link for link in urdf.link_map if link not in UNFRAMED_LINKS]
    samples = link_samples(urdf, links)
    fov, aspect = 1.0, 640 / 480
    for grasp in PEN_GRASPS:
        points, radii = held_outline(urdf, links, samples, [grasp], "pen")
        pose = frame_points(points, VIEW_DIRECTIONS[view], vertical_fov=fov, aspect=aspect,
                            padding=radii)
        # The hand's outline: every link's primitives (a sphere round each sample), not its joints.
        outline = posed_points(samples, np.array([urdf.get_transform(link) for link in links]))
        assert _outside(outline, samples.radii, pose, fov, aspect, share=0.97) == 0, grasp
        assert _outside(points, radii, pose, fov, aspect, share=0.97) == 0, grasp
