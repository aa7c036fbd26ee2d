from __future__ import annotations

import io
import math

import numpy as np
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st
from viser import transforms as vtf

from app.viewer.kinematics import (
    axis_rotations,
    joint_angles,
    kinematic_tree,
    link_distances,
    link_samples,
    link_signed_distance,
    link_transforms,
    object_signed_distance,
    posed_points,
    primitive_signed_distance,
    relative_transforms,
)
from app.viewer.placement import load_hand
from app.viewer.postures import JOINT_NAMES, HandObject, Primitive

URDF = load_hand()
TREE = kinematic_tree(URDF)

unit = st.floats(-1.0, 1.0, allow_nan=False)
coordinate = st.floats(-0.1, 0.1, allow_nan=False)
points = st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=1, max_size=20)


@st.composite
def configurations(draw: st.DrawFn) -> dict[str, float]:
    """A joint configuration within the URDF's limits."""
    config = {}
    for name in JOINT_NAMES:
        limit = URDF.joint_map[name].limit
        config[name] = draw(st.floats(limit.lower, limit.upper, allow_nan=False))
    return config


@settings(max_examples=25, deadline=None)
@given(configurations())
def test_forward_kinematics_matches_yourdfpy(config: dict[str, float]) -> None:
    poses = relative_transforms(link_transforms_of([config]), TREE.index("palm"))[0]
    URDF.update_cfg(config)
    for index, link in enumerate(TREE.links):
        np.testing.assert_allclose(poses[index], URDF.get_transform(link, "palm"), atol=1e-7)


def link_transforms_of(configs: list[dict[str, float]]) -> np.ndarray:
    """The (N, L, 4, 4) root-frame link poses of N configurations."""
    return link_transforms(TREE, joint_angles(TREE, configs))


def test_forward_kinematics_is_vectorised_over_configurations() -> None:
    a = {name: 0.3 for name in JOINT_NAMES}
    b = {name: -0.1 for name in JOINT_NAMES}
    both = link_transforms_of([a, b])
    np.testing.assert_allclose(both[0], link_transforms_of([a])[0])
    np.testing.assert_allclose(both[1], link_transforms_of([b])[0])


@settings(deadline=None)  # a loaded machine stalls single examples past the default 200 ms
@given(st.tuples(unit, unit, unit).filter(lambda v: np.linalg.norm(v) > 0.1),
       st.floats(-math.pi, math.pi))
def test_axis_rotation_is_the_exponential_map(axis: tuple[float, ...], angle: float) -> None:
    direction = np.array(axis) / np.linalg.norm(axis)
    expected = vtf.SO3.exp(direction * angle).as_matrix()
    np.testing.assert_allclose(axis_rotations(direction, np.array(angle))[:3, :3], expected,
                               atol=1e-12)


def _surface_reference(shape: str, **size: float) -> tuple[np.ndarray, object]:
    """A dense sample of the primitive's surface and an inside test: the slow, obvious way."""
    n = 160
    if shape == "sphere":
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n))
        r = size["radius"]
        surface = r * np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1)
        return surface.reshape(-1, 3), lambda p: np.linalg.norm(p, axis=1) < r
    if shape == "cylinder":
        r, h = size["radius"], size["length"] / 2
        u, z = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(-h, h, n))
        side = np.stack([r * np.cos(u), r * np.sin(u), z], -1).reshape(-1, 3)
        rho, u = np.meshgrid(np.linspace(0, r, n // 2), np.linspace(0, 2 * np.pi, n))
        cap = np.stack([rho * np.cos(u), rho * np.sin(u), np.full_like(u, h)], -1).reshape(-1, 3)
        surface = np.concatenate([side, cap, cap * [1, 1, -1]])
        return surface, lambda p: (np.linalg.norm(p[:, :2], axis=1) < r) & (np.abs(p[:, 2]) < h)
    half = np.array([size["sx"], size["sy"], size["sz"]]) / 2
    faces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        s, t = np.meshgrid(np.linspace(-half[others[0]], half[others[0]], n),
                           np.linspace(-half[others[1]], half[others[1]], n))
        for sign in (-1, 1):
            face = np.zeros((n * n, 3))
            face[:, others[0]], face[:, others[1]] = s.ravel(), t.ravel()
            face[:, axis] = sign * half[axis]
            faces.append(face)
    return np.concatenate(faces), lambda p: np.all(np.abs(p) < half, axis=1)


@settings(max_examples=30, deadline=None)
@given(points, st.sampled_from(["sphere", "cylinder", "box"]))
def test_signed_distance_matches_a_sampled_surface(
    samples: list[tuple[float, float, float]], shape: str
) -> None:
    size = {"radius": 0.03, "length": 0.08, "sx": 0.02, "sy": 0.05, "sz": 0.07}
    query = np.array(samples)
    surface, inside = _surface_reference(shape, **size)
    nearest = np.min(np.linalg.norm(query[:, None] - surface[None], axis=2), axis=1)
    expected = np.where(inside(query), -nearest, nearest)
    got = primitive_signed_distance(
        shape, query, radius=size["radius"], length=size["length"],
        size=(size["sx"], size["sy"], size["sz"]),
    )
    np.testing.assert_allclose(got, expected, atol=1.5e-3)  # the reference's sample spacing


def test_object_distance_follows_its_pose_and_parts() -> None:
    obj = HandObject("o", "o", (
        Primitive("sphere", (0, 0, 0), offset=(0.0, 0.0, 0.05), radius=0.01),
        Primitive("box", (0, 0, 0), offset=(0.0, 0.0, 0.0), size=(0.02, 0.02, 0.02)),
    ))
    quarter_turn_about_x = vtf.SO3.from_x_radians(math.pi / 2).as_matrix()
    position = np.array([0.1, 0.0, 0.0])
    # The sphere part sits at local z = 0.05, which the turn maps to palm-frame -y.
    query = np.array([[0.1, -0.05, 0.0], [0.1, -0.08, 0.0], [0.1, 0.0, 0.0], [0.13, 0.0, 0.0]])
    np.testing.assert_allclose(
        object_signed_distance(obj, quarter_turn_about_x, position, query),
        [-0.01, 0.02, -0.01, 0.02], atol=1e-12,
    )


def test_link_distance_is_its_nearest_sample_minus_radius() -> None:
    samples = link_samples(URDF, ("thdistal",))
    assert set(samples.radii) == {URDF.link_map["thdistal"].visuals[0].geometry.cylinder.radius}
    far_point = posed_points(samples, np.eye(4)[None]).max(axis=0) + [0.0, 0.0, 0.05]
    ball = HandObject("b", "b", (Primitive("sphere", (0, 0, 0), offset=(0, 0, 0), radius=0.01),))
    distances = object_signed_distance(ball, np.eye(3), far_point, samples.points)
    got = link_distances(samples, 1, distances)[0]
    assert got == pytest.approx(np.min(distances - samples.radii))
    assert 0.03 < got < 0.05


def test_link_signed_distance_uses_the_visual_shapes() -> None:
    forearm = URDF.link_map["forearm"].visuals[0].geometry.cylinder
    on_axis_top = np.array([[0.0, 0.0, forearm.length + 0.01], [0.0, 0.0, forearm.length / 2]])
    np.testing.assert_allclose(
        link_signed_distance(URDF, "forearm", np.eye(4), on_axis_top),
        [0.01, -forearm.radius], atol=1e-12,
    )


def test_tree_lists_parents_first_and_every_joint_once() -> None:
    assert TREE.parents[0] == -1 and TREE.links[0] == URDF.base_link
    assert all(parent < child for child, parent in enumerate(TREE.parents) if parent >= 0)
    assert sorted(name for name in TREE.joints if name) == sorted(JOINT_NAMES)


def test_a_prismatic_joint_is_refused() -> None:
    text = (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="s" type="prismatic"><parent link="a"/><child link="b"/>'
        '<axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.raises(ValueError, match="prismatic"):
        kinematic_tree(yourdfpy.URDF.load(io.StringIO(text)))
