"""The viewer hub: per-session scenes found through the websocket URL, with a scripted client."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import pytest
import viser

from app.viewer.scene import HandScene
from app.viewer.sessions import (
    ViewerError,
    ViewerHub,
    client_session_id,
    live_connections,
    viser_client_dir,
)
from tests.viewer.clients import free_port, viser_client, wait_for


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def hub(server: viser.ViserServer) -> ViewerHub:
    return ViewerHub(server, scene_factory=lambda client: HandScene(
        client, frame_period=0.001, steps_per_transition=4))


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
        assert hub.status(second).frames == 9 and hub.status(second).grasp_position == 2.0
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
    with viser_client(server.get_port(), "?sid=unknown"):
        time.sleep(0.3)  # the stray client gets a notice, and no session appears
    assert hub.session_count() == 0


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
