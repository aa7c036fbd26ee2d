"""Running the real service for the HTTP benchmarks: temporary databases, a uvicorn server
process on loopback, and load from another process (wrk when installed, else Python clients).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
from sqlalchemy import create_engine, text
from sqlalchemy.pool import NullPool

from app.db.engine import get_engine, session_scope
from app.services.auth import create_token
from app.services.setup import prepare_database
from tests.server import running_server as server_process

#: The PostgreSQL server the benchmarks use (a database of their own is made there and dropped).
POSTGRES_URL = os.environ.get("INHAND_BENCH_POSTGRES_URL",
                              "postgresql+psycopg://postgres@127.0.0.1:5432/test")
REPOSITORY = Path(__file__).resolve().parent.parent


@dataclass(frozen=True, slots=True)
class Request:
    """One HTTP request of a load: method, path (with query), JSON body or None."""

    method: str
    path: str
    body: str | None = None


@dataclass(frozen=True, slots=True)
class LoadResult:
    """What a load run measured."""

    requests_per_second: float
    p50_ms: float
    p99_ms: float
    requests: int
    failures: int
    tool: str


@contextmanager
def sqlite_database() -> Iterator[str]:
    """A migrated, seeded SQLite lab in a temporary directory."""
    directory = Path(tempfile.mkdtemp(prefix="inhand-bench-"))
    url = f"sqlite:///{directory / 'lab.db'}"
    try:
        prepare_database(url)
        yield url
    finally:
        get_engine(url).dispose()
        shutil.rmtree(directory, ignore_errors=True)


def postgres_available() -> str | None:
    """None if the benchmark PostgreSQL answers, else why not."""
    try:
        with _admin_engine().connect() as connection:
            connection.execute(text("SELECT 1"))
    except Exception as error:  # noqa: BLE001 - any failure means: skip PostgreSQL
        return f"{POSTGRES_URL} unreachable ({type(error).__name__})"
    return None


@contextmanager
def postgres_database() -> Iterator[str]:
    """A migrated, seeded lab in a new database on the benchmark server, dropped afterwards."""
    name = f"inhand_bench_{uuid.uuid4().hex[:10]}"
    admin = _admin_engine()
    with admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    url = POSTGRES_URL.rsplit("/", 1)[0] + f"/{name}"
    try:
        prepare_database(url)
        yield url
    finally:
        get_engine(url).dispose()
        with admin.connect() as connection:
            connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


def _admin_engine():  # type: ignore[no-untyped-def]
    return create_engine(POSTGRES_URL, poolclass=NullPool, isolation_level="AUTOCOMMIT")


def operator_token(database_url: str) -> str:
    """A fresh operator token for the lab (POST /demonstrations needs one)."""
    with session_scope(database_url, write=True) as session:
        token = create_token(session, name="bench", role="operator").token
    return token


@contextmanager
def running_server(database_url: str, *, timeout: float = 300.0) -> Iterator[str]:
    """Start `python -m bench.server` on a free loopback port; yield its base URL; stop it."""
    with server_process(database_url, timeout=timeout, command=lambda port: [
            sys.executable, "-m", "bench.server", "--database-url", database_url,
            "--port", str(port)]) as server:
        yield server.base_url


@contextmanager
def running_inhand(database_url: str, *, workers: int, timeout: float = 300.0) -> Iterator[str]:
    """Start `inhand serve --workers N` on a free loopback port; yield its base URL; stop it.

    The app as users run it, without the baselines' routes.
    """
    with server_process(database_url, workers=workers, inhand_serve=True,
                        timeout=timeout) as server:
        yield server.base_url


def warm(base_url: str, requests: Sequence[Request]) -> None:
    """Send each distinct request once, in turn, on fresh connections (so that with several
    workers more than one answers), checking that it succeeds."""
    for r in dict.fromkeys(requests):
        with httpx.Client(base_url=base_url, timeout=60.0) as client:
            response = client.request(r.method, r.path, content=r.body)
        assert response.status_code < 300, f"{r.path}: {response.status_code} {response.text}"


def failures_note(results: dict[str, LoadResult]) -> str:
    """A loud prefix for a figure whose load saw failed requests (none: empty)."""
    failed = {name: r.failures for name, r in results.items() if r.failures}
    if not failed:
        return ""
    listed = ", ".join(f"{name} {count}" for name, count in failed.items())
    return f"FAILED REQUESTS ({listed}; non-2xx or socket errors); "


def load(
    base_url: str,
    requests: Sequence[Request],
    *,
    headers: dict[str, str],
    seconds: float,
    connections: int,
) -> LoadResult:
    """Send the requests round-robin for `seconds` over `connections` keep-alive connections
    from another process; return throughput and latency."""
    if shutil.which("wrk"):
        return _wrk(base_url, requests, headers, seconds, connections)
    return _python_load(base_url, requests, headers, seconds, connections)


def _wrk(base_url: str, requests: Sequence[Request], headers: dict[str, str], seconds: float,
         connections: int) -> LoadResult:
    # Requests are formatted in init(): only then has wrk set the Host header.
    lua = ["local requests = {}", "init = function(args)"]
    header_table = "{" + ", ".join(f"[{json.dumps(k)}] = {json.dumps(v)}"
                                   for k, v in headers.items()) + "}"
    for r in requests:
        body = "nil" if r.body is None else json.dumps(r.body)
        lua.append(f"  table.insert(requests, wrk.format({json.dumps(r.method)}, "
                   f"{json.dumps(r.path)}, {header_table}, {body}))")
    lua += [
        "end",
        "local counter = 0",
        "request = function()",
        "  counter = counter + 1",
        "  return requests[(counter % #requests) + 1]",
        "end",
    ]
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as script:
        script.write("\n".join(lua) + "\n")
    try:
        output = subprocess.run(
            ["wrk", "-t1", f"-c{connections}", f"-d{seconds:g}s", "--latency", "-s",
             script.name, base_url],
            capture_output=True, text=True, check=True, timeout=seconds + 60,
        ).stdout
    finally:
        os.unlink(script.name)
    throughput = float(re.search(r"Requests/sec:\s+([\d.]+)", output).group(1))  # type: ignore[union-attr]
    count = int(re.search(r"(\d+) requests in", output).group(1))  # type: ignore[union-attr]
    failed = re.search(r"Non-2xx or 3xx responses: (\d+)", output)
    errors = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)",
                       output)
    failures = (int(failed.group(1)) if failed else 0) + (
        sum(int(g) for g in errors.groups()) if errors else 0)
    return LoadResult(throughput, _wrk_latency(output, "50%"), _wrk_latency(output, "99%"),
                      count, failures, "wrk")


def _wrk_latency(output: str, percentile: str) -> float:
    """A percentile of wrk's latency distribution, in ms."""
    value, unit = re.search(rf"^\s+{percentile}\s+([\d.]+)(us|ms|s)\s*$", output,  # type: ignore[union-attr]
                            re.MULTILINE).groups()
    return float(value) * {"us": 1e-3, "ms": 1.0, "s": 1e3}[unit]


def _python_load(base_url: str, requests: Sequence[Request], headers: dict[str, str],
                 seconds: float, connections: int) -> LoadResult:
    """Closed-loop clients in worker processes (when wrk is not installed)."""
    jobs = [(base_url, list(requests[c::connections]) or list(requests), headers, seconds)
            for c in range(connections)]
    with multiprocessing.get_context("spawn").Pool(connections) as pool:
        parts = pool.starmap(_client, jobs)
    latencies = np.concatenate([np.asarray(p[0]) for p in parts])
    failures = sum(p[1] for p in parts)
    return LoadResult(len(latencies) / seconds, float(np.percentile(latencies, 50)) * 1e3,
                      float(np.percentile(latencies, 99)) * 1e3, len(latencies), failures,
                      "python clients")


def _client(base_url: str, requests: list[Request], headers: dict[str, str],
            seconds: float) -> tuple[list[float], int]:
    """One keep-alive client sending its requests in turn until the time is up."""
    latencies: list[float] = []
    failures = 0
    with httpx.Client(base_url=base_url, headers=headers, timeout=30.0) as client:
        deadline = time.perf_counter() + seconds
        index = 0
        while time.perf_counter() < deadline:
            r = requests[index % len(requests)]
            index += 1
            began = time.perf_counter()
            response = client.request(r.method, r.path, content=r.body)
            latencies.append(time.perf_counter() - began)
            failures += response.status_code >= 300
    return latencies, failures
