"""Test helpers: a scripted viser client, free ports, waiting for a condition."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import msgspec
import viser
from viser import _messages
from websockets.sync.client import ClientConnection, connect


def free_port() -> int:
    """A loopback TCP port nobody listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@contextmanager
def viser_client(port: int, query: str) -> Iterator[ClientConnection]:
    """A websocket client speaking viser's protocol, registered by its first camera message
    (viser calls on_client_connect only then); a thread drains what the server sends."""
    with connect(f"ws://127.0.0.1:{port}/{query}", max_size=None, open_timeout=10,
                 subprotocols=[f"viser-v{viser.__version__}"]) as websocket:  # type: ignore[list-item]
        camera = _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.3, -0.4, 0.3), fov=1.0, near=0.01,
            far=100.0, image_height=480, image_width=640, look_at=(0.0, 0.0, 0.2),
            up_direction=(0.0, 0.0, 1.0))
        websocket.send(msgspec.msgpack.encode(camera.as_serializable_dict()))

        def drain() -> None:
            try:
                while True:
                    websocket.recv()
            except Exception:  # closed: the test is over
                return

        threading.Thread(target=drain, daemon=True).start()
        yield websocket


def wait_for(condition: Callable[[], bool], timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.02)
