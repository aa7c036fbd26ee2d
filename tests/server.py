"""A real `uvicorn` server process on a free loopback port, for tests that need one."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


#: How long one readiness probe may take: a loaded machine answers the first requests slowly.
PROBE_TIMEOUT_SECONDS = 10.0
#: How long a server may take to be ready before the test fails: only a failing start waits
#: this long (migrating, seeding and building the model on a machine loaded on every core).
START_TIMEOUT_SECONDS = 300.0
#: Fresh ports tried when another process took the free port before the server bound it.
PORT_ATTEMPTS = 3
#: Where servers start, so that `python -m bench.server` finds its package.
REPOSITORY = Path(__file__).resolve().parent.parent
#: Given the port, the command of a server other than the app's own (e.g. `bench.server`).
Command = Callable[[int], list[str]]


@dataclass
class ServerProcess:
    """A started server: its base URL, process, log (its stdout and stderr) and the port of
    its 3D viewer (0: none)."""

    base_url: str
    process: subprocess.Popen[bytes]
    log: Path
    viewer_port: int = 0

    @property
    def admin_token(self) -> str:
        """The local admin token in the link `inhand serve` printed."""
        found = re.search(r"#token=(\S+)", self.log.read_text(errors="replace"))
        if found is None:
            raise RuntimeError(f"no token in the server's log:\n{self.log_tail()}")
        return found.group(1)

    def kill(self) -> None:
        """SIGKILL: no shutdown hooks, no flushing, as in a power cut."""
        self.process.kill()
        self.process.wait(timeout=10)

    def log_tail(self, characters: int = 4000) -> str:
        """The end of the server's log, for a failure's message."""
        return self.log.read_text(errors="replace")[-characters:]


class _PortTaken(Exception):
    """Another process bound the port between `free_port` and the server's own bind."""


def start_server(database_url: str, *, workers: int = 1,
                 timeout: float = START_TIMEOUT_SECONDS, inhand_serve: bool = False,
                 viewer: bool = False, env: dict[str, str] | None = None,
                 command: Command | None = None, inhand_script: Path | None = None,
                 cwd: Path | None = None) -> ServerProcess:
    """Start the app on a free port and wait until it is ready.

    With uvicorn, or as the lab does, with `inhand serve` (which also makes its local admin
    token; `inhand_script` names another install's script than this interpreter's), or with
    `command(port)` when given (a uvicorn server too); with the 3D viewer on a free port of its
    own if `viewer`, in the folder `cwd` (default the repository); `env` is added to the
    server's environment. A port another process took first is retried on a fresh one.
    """
    for _ in range(PORT_ATTEMPTS):
        try:
            return _start_on_free_port(database_url, workers=workers, timeout=timeout,
                                       inhand_serve=inhand_serve, viewer=viewer, env=env or {},
                                       command=command, inhand_script=inhand_script,
                                       cwd=cwd)
        except _PortTaken:
            continue
    raise RuntimeError(f"{PORT_ATTEMPTS} free ports were taken before the server bound them")


def _start_on_free_port(database_url: str, *, workers: int, timeout: float,
                        inhand_serve: bool, viewer: bool, env: dict[str, str],
                        command: Command | None, inhand_script: Path | None,
                        cwd: Path | None) -> ServerProcess:
    """One attempt of `start_server`: ready means uvicorn logged that it listens on the port
    (so the answers come from this process, not from another that holds the port) and
    /healthz answers 200 (the viewer, if any, starts before the app answers)."""
    port = free_port()
    viewer_port = free_port() if viewer else 0
    env = dict(os.environ, INHAND_DATABASE_URL=database_url,
               INHAND_VIEWER_PORT=str(viewer_port), PYTHONUNBUFFERED="1", **env)
    script = inhand_script or Path(sys.executable).parent / "inhand"
    argv = (command(port) if command is not None else
            [str(script), "serve", "--port", str(port),
             "--viewer-port", str(viewer_port), "--workers", str(workers),
             "--database-url", database_url]
            if inhand_serve or inhand_script else
            [sys.executable, "-m", "uvicorn", "app.main:create_app", "--factory", "--host",
             "127.0.0.1", "--port", str(port), "--workers", str(workers), "--log-level",
             "info", "--no-access-log"])
    log = Path(tempfile.mkstemp(prefix=f"inhand-server-{port}-", suffix=".log")[1])
    with log.open("wb") as output:
        process = subprocess.Popen(argv, env=env, cwd=cwd or REPOSITORY, stdout=output,
                                   stderr=subprocess.STDOUT)
    server = ServerProcess(f"http://127.0.0.1:{port}", process, log, viewer_port)
    listening = f"running on http://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            tail = server.log_tail()
            log.unlink()
            if "address already in use" in tail.lower() or "cannot listen on" in tail:
                raise _PortTaken(port)
            raise RuntimeError(f"server exited with {process.returncode}:\n{tail}")
        if listening in server.log_tail() and _healthy(server.base_url):
            return server
        time.sleep(0.2)
    server.kill()
    tail = server.log_tail()
    log.unlink()
    raise RuntimeError(f"server not ready within {timeout} s:\n{tail}")


def _healthy(base_url: str) -> bool:
    """Whether /healthz answers 200 now."""
    try:
        return httpx.get(f"{base_url}/api/v1/healthz",
                         timeout=PROBE_TIMEOUT_SECONDS).status_code == 200
    except httpx.HTTPError:
        return False


@contextmanager
def running_server(database_url: str, *, workers: int = 1, inhand_serve: bool = False,
                   viewer: bool = False, env: dict[str, str] | None = None,
                   timeout: float = START_TIMEOUT_SECONDS, command: Command | None = None,
                   inhand_script: Path | None = None,
                   cwd: Path | None = None) -> Iterator[ServerProcess]:
    """A server for the block (arguments as for `start_server`), terminated afterwards."""
    server = start_server(database_url, workers=workers, inhand_serve=inhand_serve,
                          viewer=viewer, env=env, timeout=timeout, command=command,
                          inhand_script=inhand_script, cwd=cwd)
    try:
        yield server
    finally:
        if server.process.poll() is None:
            server.process.terminate()
            try:
                server.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                server.kill()
        server.log.unlink(missing_ok=True)
