"""tests/server.py: a server whose free port another process took first starts on another port,
and readiness is this server's own (not an answer from whoever holds the port)."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import httpx
import pytest

from tests import server as server_module
from tests.server import running_server


@pytest.fixture
def taken_port() -> Iterator[int]:
    """A port another process listens on (and never answers)."""
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        yield int(holder.getsockname()[1])


@pytest.mark.slow
def test_a_port_taken_before_the_bind_is_retried_on_a_fresh_one(
        database_url: str, taken_port: int, monkeypatch: pytest.MonkeyPatch) -> None:
    ports = iter([taken_port])
    real_free_port = server_module.free_port
    monkeypatch.setattr(server_module, "free_port", lambda: next(ports, None) or real_free_port())
    with running_server(database_url, timeout=300) as started:
        assert not started.base_url.endswith(f":{taken_port}")
        assert httpx.get(f"{started.base_url}/api/v1/healthz", timeout=30).status_code == 200
        assert started.process.poll() is None
        log = started.log
    assert not log.exists()
