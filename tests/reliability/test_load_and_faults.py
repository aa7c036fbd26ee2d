"""Many stations at once and a server killed mid-load: nothing acknowledged is lost or doubled."""

from __future__ import annotations

import random
import threading
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from sqlalchemy import func, select

from app.db.engine import session_scope
from app.db.tables import DemonstrationRow
from app.services.recording.integrity import count_differences
from tests.conftest import make_token
from tests.server import running_server, start_server

pytestmark = pytest.mark.slow

#: Feasible chains on the ball (hub grasps), so each submission touches several parent sets.
CHAINS = [[24, 14, 27], [24, 13], [9, 14, 24], [6, 7, 8, 24], [13, 28], [27, 26, 28]]


def _submit_many(base_url: str, token: str, client_index: int, count: int,
                 acknowledged: list[int], stop: threading.Event | None = None) -> None:
    headers = {"Authorization": f"Bearer {token}"}
    rng = random.Random(client_index)
    with httpx.Client(base_url=base_url, headers=headers, timeout=30.0) as http:
        for k in range(count):
            if stop is not None and stop.is_set():
                return
            body = {"object": "ball", "sequence": rng.choice(CHAINS),
                    "subject": f"S{client_index}"}
            try:
                response = http.post("/api/v1/demonstrations", json=body,
                                     headers={"Idempotency-Key": f"c{client_index}-{k}"})
            except httpx.HTTPError:
                return  # the server died under us
            if response.status_code == 201:
                acknowledged.append(response.json()["id"])


def _stored_ids(database_url: str) -> set[int]:
    with session_scope(database_url, snapshot=True) as session:
        return set(session.scalars(select(DemonstrationRow.id)))


def test_16_clients_x_50_submissions_keep_counts_exact(database_url: str) -> None:
    token = make_token(database_url, "operator")
    acknowledged: list[int] = []
    with running_server(database_url) as server:
        with ThreadPoolExecutor(16) as pool:
            for future in [pool.submit(_submit_many, server.base_url, token, c, 50, acknowledged)
                           for c in range(16)]:
                future.result()
        exported = httpx.get(f"{server.base_url}/api/v1/policy/export", timeout=30).json()
    assert len(acknowledged) == 800 and len(set(acknowledged)) == 800
    assert _stored_ids(database_url) == set(acknowledged)
    with session_scope(database_url, snapshot=True) as session:
        assert count_differences(session) == []
    served = sum(r["count"] for r in exported["policy"])
    with session_scope(database_url, snapshot=True) as session:
        sequences = session.scalars(select(DemonstrationRow.sequence)).all()
    assert served == sum(len(s.split("-")) - 1 for s in sequences)


@pytest.mark.parametrize("kill_after", [5, 40, 120])
def test_sigkill_mid_load_loses_nothing_acknowledged(database_url: str, kill_after: int) -> None:
    token = make_token(database_url, "operator")
    acknowledged: list[int] = []
    stop = threading.Event()
    server = start_server(database_url)
    workers = [threading.Thread(target=_submit_many,
                                args=(server.base_url, token, c, 1000, acknowledged, stop))
               for c in range(8)]
    for worker in workers:
        worker.start()
    while len(acknowledged) < kill_after:
        threading.Event().wait(0.01)
    server.kill()
    stop.set()
    for worker in workers:
        worker.join(timeout=60)
    with running_server(database_url) as restarted:
        assert httpx.get(f"{restarted.base_url}/api/v1/healthz").status_code == 200
    stored = _stored_ids(database_url)
    assert set(acknowledged) <= stored
    with session_scope(database_url, snapshot=True) as session:
        assert count_differences(session) == []
        assert session.scalar(select(func.count()).select_from(DemonstrationRow)) == len(stored)
