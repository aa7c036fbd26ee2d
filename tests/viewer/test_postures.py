from __future__ import annotations

import math

import numpy as np
import pytest
import yourdfpy

from app.model.taxonomy import vf2_digits
from app.seed import load_seed
from app.viewer.hand_model import URDF_PATH
from app.viewer.postures import (
    GRASP_IDS,
    JOINT_NAMES,
    default_objects,
    default_postures,
    grasp_posture,
    interpolate,
    open_posture,
    posture,
    sequence_frames,
)

OBJECT_KEYS = {"key", "mug_handle", "mug_body", "pen", "phone", "ball", "ladle", "book", "bottle"}


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(URDF_PATH), build_scene_graph=False, load_meshes=False)


def test_a_posture_for_every_grasp() -> None:
    assert sorted(default_postures().grasps) == list(range(1, 34))
    names = [grasp_posture(grasp_id).name for grasp_id in GRASP_IDS]
    assert (
        names[0] == "Large Diameter"
        and names[23] == "Tip Pinch"
        and names[32] == ("Inferior Pincer")
    )
    assert len(set(names)) == 33


@pytest.mark.parametrize("grasp_id", [None, *GRASP_IDS])
def test_posture_within_urdf_limits(urdf: yourdfpy.URDF, grasp_id: int | None) -> None:
    joints = open_posture() if grasp_id is None else posture(grasp_id)
    assert set(joints) == set(JOINT_NAMES)
    for name, angle in joints.items():
        limit = urdf.joint_map[name].limit
        assert limit.lower - 1e-9 <= angle <= limit.upper + 1e-9, (grasp_id, name, angle)


def test_virtual_fingers_name_urdf_frames(urdf: yourdfpy.URDF) -> None:
    links = {link.name for link in urdf.robot.links}
    for grasp_id in GRASP_IDS:
        record = grasp_posture(grasp_id)
        assert record.vf1 and record.vf2
        assert set(record.vf1 + record.vf2) <= links


def test_postures_are_distinct() -> None:
    vectors = np.array([[posture(g)[n] for n in JOINT_NAMES] for g in GRASP_IDS])
    distances = np.linalg.norm(vectors[:, None] - vectors[None], axis=2)
    assert np.all(distances[np.triu_indices(33, 1)] > math.radians(5))


def test_posture_returns_a_copy() -> None:
    posture(1)["FFJ3"] = 99.0
    assert posture(1)["FFJ3"] != 99.0


def test_nine_objects_made_of_primitives() -> None:
    objects = default_objects()
    assert set(objects) == OBJECT_KEYS
    for obj in objects.values():
        assert 1 <= len(obj.parts) <= 4
        for part in obj.parts:
            assert part.shape in {"sphere", "cylinder", "box"}
            assert all(0 <= channel <= 255 for channel in part.color)
            assert max(part.half_extent(axis) for axis in range(3)) > 0.0
            assert max(part.radius, part.length, *part.size) < 0.3  # metres


def test_interpolate_endpoints_and_monotonicity() -> None:
    a, b = posture(24), posture(1)
    assert interpolate(a, b, 0.0) == a
    assert interpolate(a, b, 1.0) == pytest.approx(b)
    ts = np.linspace(0.0, 1.0, 11)
    for name in JOINT_NAMES:
        values = np.array([interpolate(a, b, t)[name] for t in ts])
        steps = np.diff(values) * np.sign(b[name] - a[name])
        assert np.all(steps >= -1e-12)


def test_interpolate_rejects_bad_input() -> None:
    with pytest.raises(ValueError):
        interpolate(posture(1), posture(2), 1.5)
    with pytest.raises(ValueError):
        interpolate({"FFJ3": 0.0}, {"FFJ2": 0.0}, 0.5)


def test_sequence_frames_length_and_keyframes() -> None:
    frames = sequence_frames([22, 9, 29], steps_per_transition=10)
    assert len(frames) == 1 + 2 * 10
    assert frames[0] == posture(22)
    assert frames[10] == pytest.approx(posture(9))
    assert frames[-1] == pytest.approx(posture(29))
    assert sequence_frames([], 10) == []
    assert sequence_frames([5], 10) == [posture(5)]
    with pytest.raises(ValueError):
        sequence_frames([1, 2], 0)


DIGIT_PREFIX = {1: "th", 2: "ff", 3: "mf", 4: "rf", 5: "lf"}


def test_second_virtual_finger_is_the_seed_grasps() -> None:
    for grasp in load_seed().grasps:
        frames = grasp_posture(grasp.id).vf2
        expected = {DIGIT_PREFIX[digit] for digit in vf2_digits(grasp.virtual_fingers)}
        assert {frame[:2] for frame in frames} == expected, grasp.id


def test_writing_tripod_rests_the_pen_on_the_middle_finger() -> None:
    writing = grasp_posture(20)
    assert writing.vf2 == ("mfdistal",) and set(writing.vf1) == {"thtip", "fftip"}


@pytest.mark.parametrize("grasp_id", [12, 13, 26, 28])
def test_thumb_tip_is_not_curled_into_the_palm_in_disk_and_sphere_grasps(grasp_id: int) -> None:
    assert math.degrees(posture(grasp_id)["THJ1"]) <= 40


def _degrees(grasp_id: int, *names: str) -> list[float]:
    return [math.degrees(posture(grasp_id)[name]) for name in names]


@pytest.mark.parametrize(("a", "b"), [(9, 33), (24, 31), (29, 32)])
def test_look_alike_grasps_are_far_apart(a: int, b: int) -> None:
    difference = np.array(_degrees(a, *JOINT_NAMES)) - np.array(_degrees(b, *JOINT_NAMES))
    assert np.linalg.norm(difference) > 60


def test_index_shapes_follow_the_feix_descriptions() -> None:
    # Inferior Pincer: the thumb meets the extended index; Palmar Pinch: pad to pad, index bent.
    assert max(_degrees(33, "FFJ2", "FFJ1")) <= 10 < sum(_degrees(9, "FFJ2", "FFJ1")) - 20
    # Ventral: the object lies along the extended index; Stick: across the bent index's side.
    assert sum(_degrees(32, "FFJ3", "FFJ2", "FFJ1")) <= 35 < sum(_degrees(29, "FFJ2", "FFJ1")) - 40
    # Ring: the index curls round the handle into a ring with the thumb, the other fingers open;
    # Tip Pinch: the two tips meet.
    ring, tip_pinch = sum(_degrees(31, "FFJ2", "FFJ1")), sum(_degrees(24, "FFJ2", "FFJ1"))
    assert ring >= tip_pinch + 20 and sum(_degrees(31, "MFJ3", "MFJ2", "MFJ1")) <= 60
