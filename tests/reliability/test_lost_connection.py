"""PostgreSQL drops the server's connections (pg_terminate_backend, as a database restart or a
network cut would): requests in flight get a 503, the next ones succeed by themselves (the pool
pings each connection before handing it out), and nothing acknowledged is lost or doubled."""

from __future__ import annotations

import threading
from collections import Counter

import httpx
import pytest
from sqlalchemy import func, select

from app.db.engine import session_scope
from app.db.tables import DemonstrationRow
from app.services.recording.integrity import count_differences
from tests.conftest import make_token
from tests.postgres import terminate_connections
from tests.server import running_server

pytestmark = pytest.mark.slow

API = "/api/v1"
CHAINS = [[24, 14, 27], [24, 13], [9, 14, 24], [13, 28]]


@pytest.fixture
def postgres_url(database_url: str) -> str:
    if not database_url.startswith("postgresql"):
        pytest.skip("terminating connections is a PostgreSQL fault")
    return database_url


def _stored(database_url: str) -> int:
    with session_scope(database_url, snapshot=True) as session:
        assert count_differences(session) == []
        return int(session.scalar(select(func.count()).select_from(DemonstrationRow)) or 0)


def test_requests_after_the_connections_were_cut_succeed_at_once(postgres_url: str) -> None:
    headers = {"Authorization": f"Bearer {make_token(postgres_url, 'operator')}"}
    body = {"object": "ball", "sequence": [24, 14, 27], "subject": "S1"}
    with running_server(postgres_url) as server, \
            httpx.Client(base_url=server.base_url, headers=headers, timeout=30) as http:
        for _ in range(3):
            assert http.post(f"{API}/demonstrations", json=body).status_code == 201
            assert http.get(f"{API}/policy/export").status_code == 200
            assert terminate_connections(postgres_url) >= 1
            assert http.get(f"{API}/plan", params={"start": 24, "goal": 27,
                                                   "object": "ball"}).status_code == 200
            assert http.get(f"{API}/queries").status_code == 200
    assert _stored(postgres_url) == 3


def _station(base_url: str, headers: dict[str, str], index: int, count: int,
             statuses: Counter[tuple[str, int]], lock: threading.Lock,
             refusals: list[httpx.Response]) -> None:
    """Submit `count` demonstrations, retrying each with its Idempotency-Key until a 201."""
    with httpx.Client(base_url=base_url, headers=headers, timeout=30) as http:
        for k in range(count):
            body = {"object": "ball", "sequence": CHAINS[(index + k) % len(CHAINS)],
                    "subject": f"S{index}"}
            while True:
                response = http.post(f"{API}/demonstrations", json=body,
                                     headers={"Idempotency-Key": f"s{index}-{k}"})
                with lock:
                    statuses[("POST", response.status_code)] += 1
                if response.status_code != 503:
                    break
                refusals.append(response)


def _reader(base_url: str, stop: threading.Event, statuses: Counter[tuple[str, int]],
            lock: threading.Lock) -> None:
    with httpx.Client(base_url=base_url, timeout=30) as http:
        while not stop.is_set():
            for response in (http.get(f"{API}/plan", params={"start": 24, "goal": 27,
                                                             "object": "ball"}),
                             http.get(f"{API}/queries/next", params={"object": "ball"})):
                with lock:
                    statuses[("GET", response.status_code)] += 1


def test_cutting_connections_under_load_gives_503s_only_and_loses_nothing(
    postgres_url: str,
) -> None:
    headers = {"Authorization": f"Bearer {make_token(postgres_url, 'operator')}"}
    stations, per_station, cuts_wanted = 4, 30, 8
    statuses: Counter[tuple[str, int]] = Counter()
    lock = threading.Lock()
    stop = threading.Event()
    refusals: list[httpx.Response] = []
    with running_server(postgres_url) as server:
        writers = [threading.Thread(target=_station, args=(server.base_url, headers, i,
                                                           per_station, statuses, lock,
                                                           refusals))
                   for i in range(stations)]
        readers = [threading.Thread(target=_reader, args=(server.base_url, stop, statuses, lock))
                   for _ in range(2)]
        for thread in writers + readers:
            thread.start()
        cuts = 0
        while any(w.is_alive() for w in writers):
            with lock:
                answered = sum(statuses.values())
            if cuts < cuts_wanted and answered >= 15 * (cuts + 1):  # 15 answers between cuts
                terminate_connections(postgres_url)
                cuts += 1
            threading.Event().wait(0.005)
        stop.set()
        for thread in writers + readers:
            thread.join()
        after = httpx.get(f"{server.base_url}{API}/policy/export", timeout=30)
    print(f"\n{cuts} cuts, statuses {dict(sorted(statuses.items()))}, e.g. "
          f"{refusals[0].json() if refusals else None}")
    assert cuts == cuts_wanted
    assert {status for _, status in statuses} <= {200, 201, 503}
    assert all(r.headers["Retry-After"] and "retry" in r.json()["detail"][0]["msg"]
               for r in refusals)
    assert after.status_code == 200
    assert _stored(postgres_url) == stations * per_station
    assert sum(r["count"] for r in after.json()["policy"] if r["object"] == "ball") == sum(
        (len(CHAINS[(i + k) % len(CHAINS)]) - 1)
        for i in range(stations) for k in range(per_station))
