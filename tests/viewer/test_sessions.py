"""The viewer hub: per-session scenes found through the websocket URL, with a scripted client."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import numpy as np
import pytest
import viser

from app.viewer.framing import VIEW_DIRECTIONS
from app.viewer.kinematics import link_samples
from app.viewer.placement import PALM_FRAME, grasp_object_pose, load_hand
from app.viewer.postures import holding_joints
from app.viewer.scene import UNFRAMED_LINKS, HandScene, held_outline
from app.viewer.sessions import (
    ViewerError,
    ViewerHub,
    client_session_id,
    live_connections,
    viser_client_dir,
)
from tests.viewer.clients import PATIENCE_SECONDS, free_port, viser_client, wait_for


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def hub(server: viser.ViserServer) -> ViewerHub:
    return ViewerHub(server, scene_factory=lambda client: HandScene(
        client, frame_period=0.001, hold=0.004, move=0.004))


def test_the_private_connection_table_still_exists(server: viser.ViserServer) -> None:
    # If this fails, viser changed: app/viewer/sessions.py reads the websocket URL of each
    # client through ViserServer._websock_server._live_connections[client_id].request.path.
    assert live_connections(server) == {}
    assert hasattr(server._websock_server, "_live_connections")


def test_a_client_is_known_by_the_sid_of_its_websocket_url(server: viser.ViserServer) -> None:
    found: list[str | None] = []
    server.on_client_connect(lambda client: found.append(client_session_id(server, client)))
    with viser_client(server.get_port(), "?sid=abc-DEF_123"):
        wait_for(lambda: bool(found))
    assert found == ["abc-DEF_123"]


def test_a_wrong_private_table_fails_loudly(server: viser.ViserServer) -> None:
    real = server._websock_server._live_connections
    try:
        del server._websock_server._live_connections
        with pytest.raises(RuntimeError, match="_live_connections"):
            live_connections(server)
    finally:
        server._websock_server._live_connections = real


def test_the_wheel_ships_its_web_client() -> None:
    assert (viser_client_dir() / "index.html").stat().st_size > 100_000


def test_each_session_moves_only_its_own_hand(hub: ViewerHub, server: viser.ViserServer) -> None:
    first, second = hub.create_session(), hub.create_session()
    assert first != second and hub.session_count() == 2
    hub.show(first, 24, "pen")  # before any client: kept and shown on connect
    with viser_client(server.get_port(), f"?sid={first}"), \
            viser_client(server.get_port(), f"?sid={second}"):
        wait_for(lambda: hub.status(first).clients == 1 and hub.status(second).clients == 1)
        hub.play(second, [1, 24, 29], "ball")
        wait_for(lambda: not hub.status(second).playing)
        assert hub.status(second).frames == 21 and hub.status(second).grasp_position == 2.0
        one = hub.status(first)
        assert one.command.kind == "grasp" and one.command.grasps == (24,)
        assert one.command.object_id == "pen" and one.frames == 0
    wait_for(lambda: hub.status(first).clients == 0 and hub.status(second).clients == 0)


def test_pause_step_and_resume_a_session(hub: ViewerHub, server: viser.ViserServer) -> None:
    session = hub.create_session()
    with viser_client(server.get_port(), f"?sid={session}"):
        wait_for(lambda: hub.status(session).clients == 1)
        hub.play(session, [1, 24, 29], "ball", loop=True)
        paused = hub.pause(session)
        assert paused.paused and not paused.playing
        stepped = hub.step(session)
        assert stepped.grasp_position == float(int(stepped.grasp_position))
        back = hub.step(session, -1)
        assert back.grasp_position == max(stepped.grasp_position - 1, 0)
        assert hub.resume(session).playing
        hub.pause(session)


def test_steps_without_a_sequence_change_nothing(hub: ViewerHub) -> None:
    session = hub.create_session()
    hub.show(session, 3, None)
    status = hub.step(session)
    assert status.command.kind == "grasp" and not status.paused


def test_unknown_sessions_are_errors(hub: ViewerHub, server: viser.ViserServer) -> None:
    with pytest.raises(ViewerError, match="no viewer session"):
        hub.status("nope")
    with viser_client(server.get_port(), "?sid=unknown") as stray:
        wait_for(lambda: stray.received("LabelMessage", "No session"))  # a notice, and
    assert hub.session_count() == 0  # no session appears


def test_start_refuses_a_busy_port() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(RuntimeError, match=f"cannot listen on 127.0.0.1:{port}"):
            ViewerHub.start(host="127.0.0.1", port=port)


def test_start_and_stop_on_afree_port() -> None:
    port = free_port()
    hub = ViewerHub.start(host="127.0.0.1", port=port)
    try:
        assert hub.port == port
    finally:
        hub.stop()


@pytest.fixture
def scenes() -> list[HandScene]:
    return []


@pytest.fixture
def recording_hub(server: viser.ViserServer, scenes: list[HandScene]) -> ViewerHub:
    def factory(client: viser.ClientHandle) -> HandScene:
        scene = HandScene(client, frame_period=0.001, hold=0.004, move=0.004)
        scenes.append(scene)
        return scene
    return ViewerHub(server, scene_factory=factory)


TIPS = ("fftip", "mftip", "rftip", "lftip", "thtip")


def _in_image(camera: viser.CameraHandle, point: np.ndarray) -> bool:
    """Whether a world point projects inside the client's image (pinhole, up = +z)."""
    return _outside_image(camera, np.asarray(point)[None]) == 0


def _outside_image(camera: viser.CameraHandle, points: np.ndarray) -> int:
    """How many world points (N, 3) project outside the client's image (pinhole, up = +z)."""
    forward = camera.look_at - camera.position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offset = points - camera.position
    depth = offset @ forward
    limit = np.tan(camera.fov / 2)
    aspect = camera.image_width / camera.image_height
    inside = ((depth > 0) & (np.abs(offset @ up) <= limit * depth)
              & (np.abs(offset @ right) <= limit * aspect * depth))
    return int(np.sum(~inside))


def _fingertips_and_object(grasp: int, object_id: str) -> np.ndarray:
    """Fingertips and the placed object's origin (world frame), by the placement module's FK."""
    urdf = load_hand()
    pose = grasp_object_pose(urdf, grasp, object_id)
    urdf.update_cfg(holding_joints(grasp, object_id))
    palm = urdf.get_transform(PALM_FRAME)
    tips = [urdf.get_transform(tip)[:3, 3] for tip in TIPS]
    return np.array([*tips, palm[:3, :3] @ pose.position + palm[:3, 3]])


def test_the_camera_frames_fingers_and_object_whatever_the_object(
    recording_hub: ViewerHub, server: viser.ViserServer, scenes: list[HandScene]
) -> None:
    session = recording_hub.create_session()
    with viser_client(server.get_port(), f"?sid={session}"):
        wait_for(lambda: recording_hub.status(session).clients == 1)
        camera = next(iter(server.get_clients().values())).camera
        distances = {}
        for object_id, grasp in (("pen", 24), ("book", 3), ("mug_body", 2)):
            recording_hub.show(session, grasp, object_id)  # a new object: framed
            assert all(_in_image(camera, p) for p in _fingertips_and_object(grasp, object_id))
            distances[object_id] = np.linalg.norm(camera.position - camera.look_at)
        assert distances["book"] > distances["pen"]  # a big object: the camera backs off
        recording_hub.look(session, "palm")
        towards = (camera.position - camera.look_at) / distances["mug_body"]
        expected = np.array(VIEW_DIRECTIONS["palm"]) / np.linalg.norm(VIEW_DIRECTIONS["palm"])
        np.testing.assert_allclose(towards / np.linalg.norm(towards), expected, atol=1e-6)
        # A later object is framed from where the operator looks now, not from the default.
        recording_hub.show(session, 24, "pen")
        towards = camera.position - camera.look_at
        np.testing.assert_allclose(towards / np.linalg.norm(towards), expected, atol=1e-6)
        np.testing.assert_allclose(scenes[0].camera_pose.position, camera.position)


def test_speed_is_kept_per_session_and_given_to_late_views(
    recording_hub: ViewerHub, server: viser.ViserServer, scenes: list[HandScene]
) -> None:
    session = recording_hub.create_session()
    assert recording_hub.set_speed(session, 0.5).speed == 0.5
    with viser_client(server.get_port(), f"?sid={session}"):
        wait_for(lambda: recording_hub.status(session).clients == 1)
        assert scenes[0].speed == 0.5
        recording_hub.set_speed(session, 2.0)
        assert scenes[0].speed == 2.0 and recording_hub.status(session).speed == 2.0


def test_a_client_leaving_mid_playback_ends_it_quietly(server: viser.ViserServer) -> None:
    # viser marks the connection closed before it calls the disconnect callbacks; a slow one
    # ahead of the hub's keeps the hand playing to the closed connection meanwhile. A frame
    # sent then must not warn (warnings are errors here: the playback thread would die).
    server.on_client_disconnect(lambda client: time.sleep(0.3))
    scenes: list[HandScene] = []

    def factory(client: viser.ClientHandle) -> HandScene:
        scenes.append(HandScene(client, frame_period=0.001, hold=0.004, move=0.004))
        return scenes[-1]

    hub = ViewerHub(server, scene_factory=factory)
    session = hub.create_session()
    with viser_client(server.get_port(), f"?sid={session}"):
        wait_for(lambda: hub.status(session).clients == 1)
        hub.play(session, [1, 24, 29], "ball", loop=True)
        wait_for(lambda: hub.status(session).playing)
    wait_for(lambda: hub.status(session).clients == 0)
    assert not hub.status(session).playing
    assert scenes[0].join(timeout=PATIENCE_SECONDS), "the playback thread did not end"


def _hand_outline(grasp: int, object_id: str) -> np.ndarray:
    """The hand's outline beyond the wrist (every link primitive's samples, each grown by its
    radius up, down and sideways) and the held object's corners, world frame."""
    urdf = load_hand()
    links = [link for link in urdf.link_map if link not in UNFRAMED_LINKS]
    samples = link_samples(urdf, links)
    points, radii = held_outline(urdf, links, samples, [grasp], object_id)
    offsets = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    return (points[:, None, :] + radii[:, None, None] * offsets[None]).reshape(-1, 3)


def test_each_view_frames_the_grasp_shown_not_the_first_one(
    recording_hub: ViewerHub, server: viser.ViserServer
) -> None:
    session = recording_hub.create_session()
    with viser_client(server.get_port(), f"?sid={session}"):
        wait_for(lambda: recording_hub.status(session).clients == 1)
        camera = next(iter(server.get_clients().values())).camera
        recording_hub.show(session, 24, "pen")  # a new object: framed on this grasp
        for grasp in (2, 9, 32):  # the same object: the camera is left where it is
            recording_hub.show(session, grasp, "pen")
            outline = _hand_outline(grasp, "pen")
            for view in VIEW_DIRECTIONS:
                recording_hub.look(session, view)
                outside = _outside_image(camera, outline)
                assert outside == 0, f"grasp {grasp}, view {view}: {outside} points cropped"
