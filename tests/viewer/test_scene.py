from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest
import viser

from app.viewer.postures import hand_object, held_posture, holding_joints, posture
from app.viewer.scene import OBJECT_OPACITY, HandScene
from tests.viewer.clients import PATIENCE_SECONDS, wait_for


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def scene(server: viser.ViserServer) -> Iterator[HandScene]:
    scene = HandScene(server, frame_period=0.001, hold=0.004, move=0.004)
    yield scene
    scene.close()


def _cfg(scene: HandScene) -> np.ndarray:
    return np.array([scene.configuration[name] for name in scene.joint_names])


def _expected(grasp_id: int, scene: HandScene, object_id: str | None = None) -> np.ndarray:
    joints = holding_joints(grasp_id, object_id)
    return np.array([joints[name] for name in scene.joint_names])


def test_server_binds_a_real_port(server: viser.ViserServer) -> None:
    assert server.get_port() > 0
    assert server.get_host() == "127.0.0.1"


def test_show_grasp_sets_joints_and_object(scene: HandScene) -> None:
    assert len(scene.joint_names) == 24
    scene.show_grasp(24, "pen")  # the posture fitted to the pen, not the taxonomy's
    fitted = held_posture(24, "pen")
    assert fitted is not None and fitted.joints != posture(24)
    np.testing.assert_allclose(_cfg(scene), _expected(24, scene, "pen"))
    assert scene.object_id == "pen"
    scene.show_grasp(1, "mug_handle")
    assert scene.object_id == "mug_handle"
    scene.show_grasp(2)
    assert scene.object_id is None


def test_the_object_is_translucent_so_it_never_hides_the_fingers(scene: HandScene) -> None:
    scene.show_grasp(3, "book")
    nodes = scene._object_nodes
    assert len(nodes) == len(hand_object("book").parts)
    assert all(node.opacity == OBJECT_OPACITY < 1 for node in nodes)


def test_play_holds_each_grasp_and_runs_to_the_last(scene: HandScene) -> None:
    scene.play([22, 9, 29], "pen")
    # Three holds of 4 ms and two moves of 4 ms, a frame per ms: 21 frames.
    assert scene.frame_count == 21
    assert scene.join(timeout=PATIENCE_SECONDS)
    assert scene.frame_index == 20 and scene.grasp_position == 2.0
    np.testing.assert_allclose(_cfg(scene), _expected(29, scene, "pen"))
    assert not scene.playing


def test_playback_speed_is_bounded(scene: HandScene) -> None:
    scene.set_speed(0.5)
    assert scene.speed == 0.5
    for speed in (0.1, 5.0):
        with pytest.raises(ValueError, match="speed"):
            scene.set_speed(speed)
    assert scene.speed == 0.5
    with pytest.raises(ValueError, match="at least one grasp"):
        scene.play([])


def test_pause_step_resume(scene: HandScene) -> None:
    scene.play([1, 24], "ball", loop=True)
    scene.pause()
    assert not scene.join(timeout=0) and not scene.playing  # paused, not ended
    before = scene.grasp_position
    scene.step_grasp()
    assert scene.grasp_position == min(np.floor(before) + 1, 1)
    scene.resume()
    assert scene.playing
    scene.stop()
    assert scene.join(timeout=0) and not scene.playing


def test_step_grasp_moves_between_the_grasps_of_the_sequence(scene: HandScene) -> None:
    scene.play([22, 9, 29], "pen")
    assert scene.join(timeout=PATIENCE_SECONDS)
    assert scene.grasp_position == 2.0
    scene.step_grasp(-1)
    assert scene.grasp_position == 1.0 and scene.frame_index == 8  # the start of 9's hold
    np.testing.assert_allclose(_cfg(scene), _expected(9, scene, "pen"))
    scene.step_grasp(-1)
    scene.step_grasp(-1)  # stays on the first grasp
    assert scene.grasp_position == 0.0 and scene.frame_index == 0
    scene.step_grasp()
    assert scene.grasp_position == 1.0
    scene.resume()  # playback that ended is resumed from where stepping left it
    assert scene.join(timeout=PATIENCE_SECONDS) and scene.frame_index == 20


def test_pause_returns_once_no_frame_is_being_drawn(
    scene: HandScene, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn: list[int] = []
    update = scene.hand.update_cfg

    def slow_update(configuration: np.ndarray) -> None:  # a frame that takes 20 ms to send
        time.sleep(0.02)
        update(configuration)
        drawn.append(len(drawn))

    # The worker waits on this event for a resume: once it does, it draws nothing more.
    held: list[bool] = []
    wait_to_run = scene._player._running.wait

    def wait_while_paused(timeout: float | None = None) -> bool:
        held.append(not scene._player._running.is_set())
        return wait_to_run(timeout)

    monkeypatch.setattr(scene.hand, "update_cfg", slow_update)
    monkeypatch.setattr(scene._player._running, "wait", wait_while_paused)
    scene.play([1, 24, 29, 2], "ball", loop=True)
    wait_for(lambda: len(drawn) >= 3)
    scene.pause()
    frames_at_pause = len(drawn)
    wait_for(lambda: any(held))  # the worker came round to the pause
    assert not scene.playing
    assert len(drawn) == frames_at_pause, "a frame was drawn after pause() returned"
