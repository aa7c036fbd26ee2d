"""Part 4: learning over HTTP. Sustained POST /api/v1/demonstrations against a sync route of
the same app that inserts and commits one row through the app's write session (same journal
mode and synchronous level), on SQLite and on PostgreSQL; POST /demonstrations/batch per
recording against POST /demonstrations; and the time from a submission to the updated plan
with 10, 10k and 100k demonstrations already stored.

Demonstrations are sampled from the seed lab's initial policy (human-like chains that reach
their goal, `planning.sample_sequences`). The stored ones are bulk-inserted with their counts, as
the service would have stored them, before the server starts; a full model rebuild from that
database is the baseline of the submit-to-plan time (the service must not rebuild: it applies
each demonstration to the one (object, goal) slice it touched, eq. 17).
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from urllib.parse import urlencode

import httpx
import numpy as np
from sqlalchemy import insert, text, update

from app.db.engine import session_scope
from app.db.tables import CountRow, DemonstrationRow, HyperparametersRow
from app.model.learning import observations
from app.model.planning.sampling import sample_sequences
from app.seed import load_seed
from app.services.lab.state import load_snapshot
from bench.harness import Figure, Report, best_time
from bench.models import seed_lab
from bench.planning import decided_queries
from bench.policy_build import build
from bench.service import (
    LoadResult,
    Request,
    failures_note,
    load,
    operator_token,
    postgres_available,
    postgres_database,
    running_server,
    sqlite_database,
)

SECTION = "learning"
CONNECTIONS = 4
#: Recordings per POST /demonstrations/batch in the batch ingest figure.
BATCH_SIZE = 100


@dataclass(frozen=True, slots=True)
class Demonstration:
    """A demonstration in ids, as POST /demonstrations takes it."""

    object: str
    sequence: tuple[int, ...]
    subject: str

    def body(self) -> str:
        return json.dumps({"object": self.object, "sequence": list(self.sequence),
                           "subject": self.subject})


def demonstrations(count: int, seed: int = 0) -> list[Demonstration]:
    """`count` valid demonstrations sampled from the seed lab's initial policy."""
    lab = seed_lab()
    assert lab is not None, "the learning benchmarks run on the seed lab"
    data = load_seed()
    grasps, objects = [g.id for g in data.grasps], [o.id for o in data.objects]
    model = build(lab)
    rng = np.random.default_rng(seed)
    found: list[Demonstration] = []
    queries = decided_queries(model, 10_000)
    while len(found) < count:
        for m, start, goal in queries[: max(1, min(len(queries), count - len(found)))]:
            weights = model.prior.q[m, :, goal, :]
            sampled = sample_sequences(weights, start, goal, model.horizon, 1, rng)
            if sampled.reached_goal[0]:
                chain = sampled.chains()[0]
                found.append(Demonstration(objects[m], tuple(grasps[g] for g in chain),
                                           f"S{len(found) % 5 + 1}"))
        rng.shuffle(queries)
    return found[:count]


def run(report: Report, *, quick: bool) -> None:
    """Ingest on SQLite and PostgreSQL, then submit-to-plan at three sizes of the log."""
    run_ingest(report, quick=quick)
    _submit_to_plan(report, quick=quick)


def run_ingest(report: Report, *, quick: bool) -> None:
    """Only the write figures: ingest on SQLite and PostgreSQL (`--only ingest`)."""
    seconds = 2.0 if quick else 10.0
    bodies = demonstrations(400)
    with sqlite_database() as url:
        _ingest(report, url, "SQLite", bodies, seconds, quick=quick)
    reason = postgres_available()
    if reason is None:
        with postgres_database() as url:
            _ingest(report, url, "PostgreSQL", bodies, seconds, quick=quick)
    else:
        report.skip("learning (PostgreSQL)", reason)


def _ingest(report: Report, url: str, database: str, bodies: Sequence[Demonstration],
            seconds: float, *, quick: bool) -> None:
    """Sustained demonstrations per second against one-row inserts: the best of two rounds
    each, alternating (one round of 2 s, as --quick ran, moved PostgreSQL's ratio 0.49-0.60x
    between runs of the same code)."""
    token = operator_token(url)
    headers = {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
    posts = [Request("POST", "/api/v1/demonstrations", d.body()) for d in bodies]
    rows = [Request("POST", "/bench/row", json.dumps({"payload": d.body()})) for d in bodies]
    batches = [Request("POST", "/api/v1/demonstrations/batch", json.dumps(
        {"recordings": [json.loads(d.body()) for d in bodies[first:first + BATCH_SIZE]]}))
        for first in range(0, len(bodies), BATCH_SIZE)]
    rounds: dict[str, list[LoadResult]] = {"demonstrations": [], "row": [], "batch": []}
    with running_server(url) as base_url:
        load(base_url, posts[:50] + rows[:50] + batches[:1], headers=headers, seconds=1.0,
             connections=CONNECTIONS)
        for _ in range(2):
            rounds["row"].append(load(base_url, rows, headers=headers, seconds=seconds,
                                      connections=CONNECTIONS))
            rounds["demonstrations"].append(load(base_url, posts, headers=headers,
                                                 seconds=seconds, connections=CONNECTIONS))
            rounds["batch"].append(load(base_url, batches, headers=headers,
                                        seconds=seconds, connections=CONNECTIONS))
    best = {name: max(results, key=lambda r: r.requests_per_second)
            for name, results in rounds.items()}
    ours, base = best["demonstrations"], best["row"]
    report.series[f"ingest_{database}"] = {name: [asdict(r) for r in results]
                                           for name, results in rounds.items()}
    note = failures_note(best) + (
        f"{ours.tool}, {CONNECTIONS} connections, {seconds:g} s rounds; POST /bench/row")
    report.add(Figure(SECTION, f"POST /demonstrations vs one-row insert, {database}",
                      ours.requests_per_second, base.requests_per_second, "req/s",
                      ours.requests_per_second / base.requests_per_second, 0.5, note))
    report.add(Figure(SECTION, f"POST /demonstrations p99, {database} (row as baseline)",
                      ours.p99_ms, base.p99_ms, "ms", base.p99_ms / ours.p99_ms, None))
    per_recording = best["batch"].requests_per_second * BATCH_SIZE
    report.add(Figure(
        SECTION, f"batch ingest per recording vs per request, {database}", per_recording,
        ours.requests_per_second, "rec/s", per_recording / ours.requests_per_second, 10.0,
        failures_note({"batch": best["batch"]})
        + f"POST /demonstrations/batch of {BATCH_SIZE} against POST /demonstrations"))


def _submit_to_plan(report: Report, *, quick: bool) -> None:
    """Median time from POST /demonstrations to the plan it changed, at three log sizes: one
    server per size, all running, probed in turn so that other load on the machine falls on
    every size alike."""
    sizes = (10, 10_000, 100_000)
    trips = 40 if quick else 200
    probes = demonstrations(trips, seed=1)
    pool = demonstrations(1000, seed=2)
    with ExitStack() as stack:
        clients, rebuilds = {}, {}
        for stored in sizes:
            url = stack.enter_context(sqlite_database())
            _prefill(url, pool[:stored] if stored <= len(pool) else _repeat(pool, stored))
            rebuilds[stored] = best_time(lambda url=url: _rebuild(url), repeat=1 if quick else 3)
            token = operator_token(url)
            base_url = stack.enter_context(running_server(url))
            clients[stored] = stack.enter_context(httpx.Client(
                base_url=base_url, headers={"Authorization": f"Bearer {token}"}, timeout=60.0))
            _round_trip(clients[stored], probes[0])  # the model is built, the path warm
        seconds: dict[int, list[float]] = {stored: [] for stored in sizes}
        for d in probes:
            for stored in sizes:
                seconds[stored].append(_round_trip(clients[stored], d))
    medians = {stored: float(np.median(values)) for stored, values in seconds.items()}
    for stored in sizes:
        report.series[f"submit_to_plan_{stored}"] = {"seconds": seconds[stored],
                                                    "rebuild_seconds": rebuilds[stored]}
        report.add(Figure(
            SECTION, f"submit -> updated plan, {stored:,} stored (rebuild as baseline)",
            medians[stored] * 1e3, rebuilds[stored] * 1e3, "ms", rebuilds[stored] / medians[stored],
            None, f"median of {trips} POST + GET /plan round trips; p99 "
            f"{np.percentile(seconds[stored], 99) * 1e3:.1f} ms; baseline: full model rebuild"))
    report.add(Figure(
        SECTION, "submit -> plan: 10 stored vs 100,000 stored", medians[sizes[-1]] * 1e3,
        medians[sizes[0]] * 1e3, "ms", medians[sizes[0]] / medians[sizes[-1]], 0.8,
        "cost independent of the log: ratio of the medians (1 = equal)"))


def _repeat(pool: Sequence[Demonstration], count: int) -> list[Demonstration]:
    """`count` demonstrations cycling through `pool` (a large log of realistic entries)."""
    return [pool[i % len(pool)] for i in range(count)]


def _prefill(url: str, stored: Sequence[Demonstration]) -> None:
    """Insert demonstrations and their counts as the service stores them, in one transaction,
    and bump the revision so that any cache rebuilds."""
    counts: Counter[tuple[str, int, int, int]] = Counter()
    for d in stored:
        for o in observations(list(d.sequence), horizon=len(d.sequence)):
            counts[d.object, o.state, o.goal, o.action] += 1
    now = datetime.now(UTC)
    rows = [{"object_id": d.object, "sequence": "-".join(map(str, d.sequence)),
             "start": d.sequence[0], "goal": d.sequence[-1], "subject": d.subject,
             "operator": "bench", "notes": "", "created_at": now} for d in stored]
    with session_scope(url, write=True) as session:
        for first in range(0, len(rows), 10_000):
            session.execute(insert(DemonstrationRow), rows[first:first + 10_000])
        session.execute(insert(CountRow), [
            {"object_id": m, "state": i, "goal": f, "action": j, "count": n}
            for (m, i, f, j), n in counts.items()])
        session.execute(update(HyperparametersRow).values(
            revision=HyperparametersRow.revision + 1))
    if url.startswith("sqlite"):  # fold the bulk insert's WAL in now, not during the trips
        with session_scope(url) as session:
            session.execute(text("PRAGMA wal_checkpoint(TRUNCATE)"))


def _rebuild(url: str) -> None:
    """What the service must not do per submission: load everything and rebuild the model."""
    with session_scope(url, snapshot=True) as session:
        load_snapshot(session)


def _round_trip(client: httpx.Client, d: Demonstration) -> float:
    """Seconds from sending the demonstration to receiving the learned plan it changed."""
    query = urlencode({"start": d.sequence[0], "goal": d.sequence[-1], "object": d.object,
                       "k": 3, "policy": "learned"})
    began = time.perf_counter()
    posted = client.post("/api/v1/demonstrations", content=d.body(),
                         headers={"Content-Type": "application/json"})
    planned = client.get(f"/api/v1/plan?{query}")
    elapsed = time.perf_counter() - began
    assert posted.status_code == 201, posted.text
    assert planned.status_code == 200 and planned.json()["sequences"], planned.text
    return elapsed
