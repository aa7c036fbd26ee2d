"""Several workers on one port, each listening on a socket of its own (`SO_REUSEPORT`).

uvicorn's supervisor hands every worker the one socket it bound, and asyncio's accept loop
takes every pending connection at one wake-up: when clients open their keep-alive connections
in a burst, the worker that wakes first can serve all of them while the other idles (the
bench's two-worker rounds came out 1.0x or 1.5x one worker, by chance). With a socket per
worker, each bound to the port with `SO_REUSEPORT`, the kernel spreads new connections over
the workers' sockets.
"""

from __future__ import annotations

import logging
import socket

import uvicorn
from uvicorn.supervisors import Multiprocess

logger = logging.getLogger("uvicorn.error")


def reuse_port_supported() -> bool:
    """Whether this system spreads connections over sockets sharing a port (Linux does)."""
    return hasattr(socket, "SO_REUSEPORT")


class WorkerListener:
    """What the supervisor hands each worker it starts: a socket bound with `SO_REUSEPORT`.

    Pickled into the worker (uvicorn starts them with multiprocessing's spawn), it arrives as a
    fresh socket of that worker's own, bound to the address with `SO_REUSEPORT`; the worker's server
    listens on it.
    """

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port

    def __reduce__(self) -> tuple[object, tuple[str, int]]:
        return bind_shared_port, (self.host, self.port)


def _tcp_socket(host: str) -> socket.socket:
    """A TCP socket of the host's address family (IPv6 for an address with a colon)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    return socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)


def bind_shared_port(host: str, port: int) -> socket.socket:
    """A TCP socket bound to (host, port) with `SO_REUSEPORT`, not yet listening."""
    sock = _tcp_socket(host)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    return sock


def reserve_port(host: str, port: int) -> socket.socket:
    """Hold (host, port) for the workers, refused when any other socket holds it; never listening.

    Refused (EADDRINUSE) when any other socket holds it, another lab's workers included (a first
    bind without `SO_REUSEPORT` checks that), then bound with `SO_REUSEPORT` and never listening, so
    that it takes no connections itself.
    """
    with _tcp_socket(host) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        probe.bind((host, port))
        port = probe.getsockname()[1]  # port 0: the one the system chose
    return bind_shared_port(host, port)


def run_workers(config: uvicorn.Config) -> None:
    """Serve `config.workers` workers under uvicorn's supervisor, each on its own socket.

    Raises OSError when the port is taken."""
    held = reserve_port(config.host, config.port)
    port = held.getsockname()[1]
    try:
        logger.info("Uvicorn running on http://%s:%d (Press CTRL+C to quit)", config.host, port)
        listener: object = WorkerListener(config.host, port)
        Multiprocess(config, sockets=[listener]).run()  # type: ignore[list-item]
    finally:
        held.close()
