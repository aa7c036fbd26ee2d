"""Test helpers: a scripted viser client, free ports, waiting for a condition."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import msgspec
import viser
import zstandard
from viser import _messages
from websockets.sync.client import ClientConnection, connect


def free_port() -> int:
    """A loopback TCP port nobody listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


#: How long a condition may take to come true before a test fails: only a failing test waits
#: this long, so it is generous enough for a machine loaded on every core.
PATIENCE_SECONDS = 60.0


@dataclass
class ScriptedClient:
    """A connected viser client and the scene messages it received so far, decoded."""

    websocket: ClientConnection
    messages: list[dict[str, Any]] = field(default_factory=list)

    def received(self, kind: str, text: str = "") -> bool:
        """Whether a message of this kind (e.g. "LabelMessage") containing `text` arrived."""
        return any(m.get("type") == kind and text in str(m) for m in list(self.messages))


def decode_window(window: bytes) -> list[dict[str, Any]]:
    """The messages of one websocket frame of viser 1.1: its uncompressed and compressed
    sizes (8 bytes each, little-endian), then zstd-compressed msgpack of {"messages": [...]}
    (viser/infra/_infra.py, `_message_producer`), then binary buffers."""
    size = int.from_bytes(window[:8], "little")
    compressed = int.from_bytes(window[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(window[16:16 + compressed],
                                                    max_output_size=size)
    return list(msgspec.msgpack.decode(inner)["messages"])


@contextmanager
def viser_client(port: int, query: str) -> Iterator[ScriptedClient]:
    """A websocket client speaking viser's protocol, registered by its first camera message
    (viser calls on_client_connect only then); a thread decodes what the server sends."""
    with connect(f"ws://127.0.0.1:{port}/{query}", max_size=None,
                 open_timeout=PATIENCE_SECONDS,
                 subprotocols=[f"viser-v{viser.__version__}"]) as websocket:  # type: ignore[list-item]
        camera = _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.3, -0.4, 0.3), fov=1.0, near=0.01,
            far=100.0, image_height=480, image_width=640, look_at=(0.0, 0.0, 0.2),
            up_direction=(0.0, 0.0, 1.0))
        websocket.send(msgspec.msgpack.encode(camera.as_serializable_dict()))
        client = ScriptedClient(websocket)

        def drain() -> None:
            try:
                while True:
                    window = websocket.recv()
                    if isinstance(window, bytes):
                        client.messages.extend(decode_window(window))
            except Exception:  # closed: the test is over
                return

        threading.Thread(target=drain, daemon=True).start()
        yield client


def wait_for(condition: Callable[[], bool], timeout: float = PATIENCE_SECONDS) -> None:
    """Return once `condition()` is true; fail the test if it is still false after `timeout`."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not true within {timeout} s: {condition}")
        time.sleep(0.02)
