"""Part 3: GET /api/v1/plan over HTTP against a trivial JSON endpoint of the same app.

One uvicorn server process on loopback with a fresh SQLite lab; the load comes from another
process (wrk, else Python clients) over keep-alive connections, cycling through random
(start, goal, object) queries that have a chain. The two endpoints are loaded in alternation,
twice each, and each keeps its best round (the least disturbed by other load).
"""

from __future__ import annotations

from dataclasses import asdict
from urllib.parse import urlencode

from app.seed import load_seed
from bench.harness import Figure, Report
from bench.models import seed_lab
from bench.planning import decided_queries
from bench.policy_build import build
from bench.service import (
    LoadResult,
    Request,
    failures_note,
    load,
    running_server,
    sqlite_database,
)

SECTION = "http"
CONNECTIONS = 8


def plan_requests(count: int, k: int = 3) -> list[Request]:
    """GET /plan for random seed queries that have a chain, in grasp and object ids."""
    lab = seed_lab()
    assert lab is not None, "the HTTP benchmarks run on the seed lab"
    seed = load_seed()
    grasps, objects = [g.id for g in seed.grasps], [o.id for o in seed.objects]
    return [
        Request("GET", "/api/v1/plan?" + urlencode({
            "start": grasps[start], "goal": grasps[goal], "object": objects[m], "k": k,
            "policy": "learned"}))
        for m, start, goal in decided_queries(build(lab), count)
    ]


def run(report: Report, *, quick: bool) -> None:
    """Throughput and latency of /plan against the trivial endpoint."""
    seconds = 2.0 if quick else 10.0
    plans = plan_requests(200)
    trivial = [Request("GET", "/bench/trivial")]
    with sqlite_database() as url, running_server(url) as base_url:
        load(base_url, plans + trivial, headers={}, seconds=1.0, connections=CONNECTIONS)
        rounds: dict[str, list[LoadResult]] = {"plan": [], "trivial": []}
        for _ in range(2):
            rounds["trivial"].append(load(base_url, trivial, headers={}, seconds=seconds,
                                          connections=CONNECTIONS))
            rounds["plan"].append(load(base_url, plans, headers={}, seconds=seconds,
                                       connections=CONNECTIONS))
    best = {name: max(results, key=lambda r: r.requests_per_second)
            for name, results in rounds.items()}
    plan, base = best["plan"], best["trivial"]
    report.series["http"] = {name: [asdict(r) for r in results]
                             for name, results in rounds.items()}
    note = failures_note(best) + (
        f"{plan.tool}, {CONNECTIONS} connections, {seconds:g} s rounds, SQLite, k=3 learned;"
        f" trivial: GET /bench/trivial")
    report.add(Figure(SECTION, "GET /plan throughput vs trivial endpoint",
                      plan.requests_per_second, base.requests_per_second, "req/s",
                      plan.requests_per_second / base.requests_per_second, 0.8, note))
    report.add(Figure(SECTION, "GET /plan p50 latency (trivial as baseline)", plan.p50_ms,
                      base.p50_ms, "ms", base.p50_ms / plan.p50_ms, None))
    report.add(Figure(SECTION, "GET /plan p99 latency (trivial as baseline)", plan.p99_ms,
                      base.p99_ms, "ms", base.p99_ms / plan.p99_ms, None))
