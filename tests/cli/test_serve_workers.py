"""`inhand serve --workers 2`: each worker listens on a socket of its own, so that connections
opened in one burst (a load generator's, a fleet's restart) land on both workers, and a port
another lab holds is refused."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from tests.server import running_server
from tests.viewer.clients import wait_for

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)"),
]

CONNECTIONS = 16


def _sockets(port: int, state: str) -> set[int]:
    """Inodes of the IPv4 TCP sockets on local `port` in `state` (0A listen, 01 established)."""
    inodes = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        fields = line.split()
        if int(fields[1].split(":")[1], 16) == port and fields[3] == state:
            inodes.add(int(fields[9]))
    return inodes


def _children(pid: int) -> list[int]:
    """The processes `pid` started (the supervisor's workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError):
                continue
            if parent == pid:
                found.append(int(entry.name))
    return found


def _socket_inodes(pid: int) -> set[int]:
    """Inodes of the sockets process `pid` holds open."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(int(target[8:-1]))
    return inodes


def _served(connection: socket.socket) -> bytes:
    """Send GET /healthz on a kept-alive connection and read the answer's status line."""
    connection.sendall(b"GET /api/v1/healthz HTTP/1.1\r\nHost: lab\r\n\r\n")
    return connection.recv(65536).split(b"\r\n", 1)[0]


def _listening_workers(supervisor: int, port: int) -> dict[int, set[int]]:
    """The supervisor's workers that listen on `port` now, with their listening sockets."""
    listening = _sockets(port, "0A")
    held = {}
    for worker in _children(supervisor):
        try:
            inodes = _socket_inodes(worker) & listening
        except OSError:  # ended meanwhile (multiprocessing's helpers come and go)
            continue
        if inodes:
            held[worker] = inodes
    return held


def test_a_burst_of_connections_lands_on_both_workers(database_url: str) -> None:
    with running_server(database_url, workers=2, inhand_serve=True, timeout=180) as server:
        port = int(server.base_url.rsplit(":", 1)[1])
        # The first worker's answer says nothing of the second: each is asked for its socket.
        wait_for(lambda: len(_listening_workers(server.process.pid, port)) == 2, timeout=180)
        held_sockets = _listening_workers(server.process.pid, port)
        workers = list(held_sockets)
        listening = _sockets(port, "0A")
        assert len(listening) == 2  # one socket each; uvicorn alone shares one
        assert set().union(*held_sockets.values()) == listening
        connections = [socket.create_connection(("127.0.0.1", port)) for _ in range(CONNECTIONS)]
        try:
            assert {_served(c) for c in connections} == {b"HTTP/1.1 200 OK"}
            established = _sockets(port, "01")
            held = {w: len(_socket_inodes(w) & established) for w in workers}
            assert sum(held.values()) == CONNECTIONS
            # All 16 on one socket of two by the kernel's hash: p = 2 * 2**-16.
            assert sorted(held.values())[-2] > 0, held
        finally:
            for connection in connections:
                connection.close()


def test_a_port_held_by_another_lab_is_refused(database_url: str) -> None:
    with running_server(database_url, workers=2, inhand_serve=True, timeout=180) as server:
        port = int(server.base_url.rsplit(":", 1)[1])
        wait_for(lambda: len(_listening_workers(server.process.pid, port)) == 2, timeout=180)
        second = subprocess.run(
            [str(Path(sys.executable).parent / "inhand"), "serve", "--workers", "2",
             "--viewer-port", "0", "--port", str(port), "--database-url", database_url],
            capture_output=True, text=True, timeout=120, check=False)
        assert second.returncode == 3
        assert f"cannot listen on 127.0.0.1:{port}" in second.stderr
        assert "Address already in use" in second.stderr
        assert len(_sockets(port, "0A")) == 2  # the first lab's workers, alone
