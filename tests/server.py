"""A real `uvicorn` server process on a free loopback port, for tests that need one."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@dataclass
class ServerProcess:
    """A started server: its base URL and process."""

    base_url: str
    process: subprocess.Popen[bytes]

    def kill(self) -> None:
        """SIGKILL: no shutdown hooks, no flushing, as in a power cut."""
        self.process.kill()
        self.process.wait(timeout=10)


def start_server(database_url: str, *, workers: int = 1, timeout: float = 60.0,
                 inhand_serve: bool = False) -> ServerProcess:
    """Start the app on a free port and wait until /healthz answers: with uvicorn, or as the
    lab does, with `inhand serve` (which also makes its local admin token)."""
    port = free_port()
    env = dict(os.environ, INHAND_DATABASE_URL=database_url, INHAND_VIEWER_PORT="0")
    command = ([str(Path(sys.executable).parent / "inhand"), "serve", "--port", str(port),
                "--viewer-port", "0", "--workers", str(workers), "--database-url", database_url]
               if inhand_serve else
               [sys.executable, "-m", "uvicorn", "app.main:create_app", "--factory", "--host",
                "127.0.0.1", "--port", str(port), "--workers", str(workers), "--log-level",
                "warning"])
    process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    base_url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited with {process.returncode}")
        try:
            if httpx.get(f"{base_url}/api/v1/healthz", timeout=1.0).status_code == 200:
                return ServerProcess(base_url, process)
        except httpx.HTTPError:
            time.sleep(0.1)
    process.kill()
    raise RuntimeError("server did not become healthy in time")


@contextmanager
def running_server(database_url: str, *, workers: int = 1, inhand_serve: bool = False,
                   timeout: float = 60.0) -> Iterator[ServerProcess]:
    """A server for the block; terminated afterwards."""
    server = start_server(database_url, workers=workers, inhand_serve=inhand_serve,
                          timeout=timeout)
    try:
        yield server
    finally:
        if server.process.poll() is None:
            server.process.terminate()
            try:
                server.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()
