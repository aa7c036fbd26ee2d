from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import viser

from app.viewer.postures import posture
from app.viewer.scene import HandScene


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def scene(server: viser.ViserServer) -> Iterator[HandScene]:
    scene = HandScene(server, frame_period=0.001, steps_per_transition=4)
    yield scene
    scene.close()


def _cfg(scene: HandScene) -> np.ndarray:
    return np.array([scene.configuration[name] for name in scene.joint_names])


def _expected(grasp_id: int, scene: HandScene) -> np.ndarray:
    joints = posture(grasp_id)
    return np.array([joints[name] for name in scene.joint_names])


def test_server_binds_a_real_port(server: viser.ViserServer) -> None:
    assert server.get_port() > 0
    assert server.get_host() == "127.0.0.1"


def test_show_grasp_sets_joints_and_object(scene: HandScene) -> None:
    assert len(scene.joint_names) == 24
    scene.show_grasp(24, "pen")
    np.testing.assert_allclose(_cfg(scene), _expected(24, scene))
    assert scene.object_id == "pen"
    scene.show_grasp(1, "mug_handle")
    assert scene.object_id == "mug_handle"
    scene.show_grasp(2)
    assert scene.object_id is None


def test_play_runs_to_the_last_grasp(scene: HandScene) -> None:
    scene.play([22, 9, 29], "pen")
    assert scene.frame_count == 9
    assert scene.join(timeout=10)
    assert scene.frame_index == 8
    np.testing.assert_allclose(_cfg(scene), _expected(29, scene))
    assert not scene.playing


def test_pause_step_resume(scene: HandScene) -> None:
    scene.play([1, 24], "ball", loop=True)
    scene.pause()
    assert not scene.join(timeout=0.05) and not scene.playing
    before = scene.frame_index
    scene.step()
    assert scene.frame_index == min(before + 1, scene.frame_count - 1)
    scene.resume()
    assert scene.playing
    scene.stop()
    assert scene.join(timeout=0) and not scene.playing


def test_step_grasp_moves_between_the_grasps_of_the_sequence(scene: HandScene) -> None:
    scene.play([22, 9, 29], "pen")
    assert scene.join(timeout=10)
    assert scene.steps_per_transition == 4 and scene.frame_index == 8
    scene.step_grasp(-1)
    assert scene.frame_index == 4
    np.testing.assert_allclose(_cfg(scene), _expected(9, scene))
    scene.step_grasp(-1)
    scene.step_grasp(-1)  # stays on the first grasp
    assert scene.frame_index == 0
    scene.step_grasp()
    assert scene.frame_index == 4
    scene.resume()  # playback that ended is resumed from where stepping left it
    assert scene.join(timeout=10) and scene.frame_index == 8
