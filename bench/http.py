"""Part 3: the read routes over HTTP against the stack's own limit, and two workers against one.

One uvicorn server process on loopback with a fresh SQLite lab; the load comes from another
process (wrk, else Python clients) over keep-alive connections. GET /plan (k = 3, learned
policy) cycles through random (start, goal, object) queries that have a chain, GET /plan/samples
(n = 10) through the same, GET /queries/next through the objects. The baseline is an async
route of the same app returning constant JSON (`bench.server`): same middleware, same server,
same run. The routes and the baseline are loaded in alternation, round by round, and each keeps
its best round (the least disturbed by other load).

Then `inhand serve --workers 2 --viewer-port 0` against `--workers 1` on PostgreSQL (GET /plan,
alternating), when the benchmark PostgreSQL answers.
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
    postgres_available,
    postgres_database,
    running_inhand,
    running_server,
    sqlite_database,
    warm,
)

SECTION = "http"
CONNECTIONS = 8
#: Route name -> (throughput target against the async constant route, what it asks).
TARGETS = {"plan": (0.8, "k=3, learned"), "queries/next": (0.5, "per object, learned"),
           "plan/samples": (0.5, "n=10, learned")}
#: GET /plan's p99 may be at most this many times the constant route's.
PLAN_P99_TARGET = 2.0
#: Two workers' /plan throughput against one worker's, on PostgreSQL.
WORKERS_TARGET = 1.5


def _queries(count: int) -> list[tuple[int, int, str]]:
    """Random seed queries (start, goal, object) that have a chain, in grasp and object ids."""
    lab = seed_lab()
    assert lab is not None, "the HTTP benchmarks run on the seed lab"
    seed = load_seed()
    grasps, objects = [g.id for g in seed.grasps], [o.id for o in seed.objects]
    return [(grasps[start], grasps[goal], objects[m])
            for m, start, goal in decided_queries(build(lab), count)]


def plan_requests(count: int, k: int = 3) -> list[Request]:
    """GET /plan for random seed queries that have a chain."""
    return [Request("GET", "/api/v1/plan?" + urlencode({
        "start": start, "goal": goal, "object": item, "k": k, "policy": "learned"}))
        for start, goal, item in _queries(count)]


def sample_requests(count: int, n: int = 10) -> list[Request]:
    """GET /plan/samples (n sequences, a seed per query) for random seed queries."""
    return [Request("GET", "/api/v1/plan/samples?" + urlencode({
        "start": start, "goal": goal, "object": item, "n": n, "seed": index,
        "policy": "learned"}))
        for index, (start, goal, item) in enumerate(_queries(count))]


def next_query_requests() -> list[Request]:
    """GET /queries/next for each seed object."""
    return [Request("GET", "/api/v1/queries/next?" + urlencode({"object": o.id,
                                                                 "policy": "learned"}))
            for o in load_seed().objects]


def run(report: Report, *, quick: bool) -> None:
    """Throughput and latency of the read routes against the async constant route; then two
    workers against one on PostgreSQL."""
    seconds = 2.0 if quick else 10.0
    loads = {"plan": plan_requests(200), "queries/next": next_query_requests(),
             "plan/samples": sample_requests(200)}
    trivial = [Request("GET", "/bench/trivial")]
    rounds: dict[str, list[LoadResult]] = {name: [] for name in ["trivial", *loads]}
    with sqlite_database() as url, running_server(url) as base_url:
        # Steady state: every distinct query answered once (memoised per revision) before the
        # rounds; on a loaded machine a short warm-up load would not reach them all.
        warm(base_url, [r for requests in loads.values() for r in requests])
        load(base_url, [r for requests in loads.values() for r in requests] + trivial,
             headers={}, seconds=1.0, connections=CONNECTIONS)
        for _ in range(2):
            rounds["trivial"].append(load(base_url, trivial, headers={}, seconds=seconds,
                                          connections=CONNECTIONS))
            for name, requests in loads.items():
                rounds[name].append(load(base_url, requests, headers={}, seconds=seconds,
                                         connections=CONNECTIONS))
    best = {name: max(results, key=lambda r: r.requests_per_second)
            for name, results in rounds.items()}
    base = best["trivial"]
    report.series["http"] = {name: [asdict(r) for r in results]
                             for name, results in rounds.items()}
    common = (f"{base.tool}, {CONNECTIONS} connections, {seconds:g} s rounds, SQLite; "
              "baseline: async GET /bench/trivial")
    for name, (target, asked) in TARGETS.items():
        ours = best[name]
        report.add(Figure(SECTION, f"GET /{name} throughput vs async constant route",
                          ours.requests_per_second, base.requests_per_second, "req/s",
                          ours.requests_per_second / base.requests_per_second, target,
                          failures_note({name: ours, "trivial": base}) + f"{asked}; {common}"))
    plan = best["plan"]
    report.add(Figure(SECTION, "GET /plan p50 latency (constant route as baseline)",
                      plan.p50_ms, base.p50_ms, "ms", base.p50_ms / plan.p50_ms, None))
    # ratio = baseline p99 / ours: p99 <= 2x the baseline's is a ratio >= 0.5.
    report.add(Figure(SECTION, "GET /plan p99 latency (constant route as baseline)",
                      plan.p99_ms, base.p99_ms, "ms", base.p99_ms / plan.p99_ms,
                      1 / PLAN_P99_TARGET, f"target: p99 <= {PLAN_P99_TARGET:g}x the baseline's"))
    _two_workers(report, loads["plan"], seconds)


def _two_workers(report: Report, plans: list[Request], seconds: float) -> None:
    """GET /plan on `inhand serve --workers 2` against `--workers 1`, PostgreSQL, alternating."""
    reason = postgres_available()
    if reason is not None:
        report.skip("http (two workers, PostgreSQL)", reason)
        return
    rounds: dict[int, list[LoadResult]] = {1: [], 2: []}
    with postgres_database() as url, running_inhand(url, workers=1) as one, \
            running_inhand(url, workers=2) as two:
        servers = {1: one, 2: two}
        for base_url in servers.values():
            for _ in range(2):  # each worker (the kernel spreads connections) sees each query
                warm(base_url, plans)
            load(base_url, plans, headers={}, seconds=1.0, connections=CONNECTIONS)
        for _ in range(2):
            for workers, base_url in servers.items():
                rounds[workers].append(load(base_url, plans, headers={}, seconds=seconds,
                                            connections=CONNECTIONS))
    best = {workers: max(results, key=lambda r: r.requests_per_second)
            for workers, results in rounds.items()}
    report.series["http_workers_postgresql"] = {
        str(workers): [asdict(r) for r in results] for workers, results in rounds.items()}
    report.add(Figure(
        SECTION, "GET /plan, 2 workers vs 1, PostgreSQL", best[2].requests_per_second,
        best[1].requests_per_second, "req/s",
        best[2].requests_per_second / best[1].requests_per_second, WORKERS_TARGET,
        failures_note({"2 workers": best[2], "1 worker": best[1]})
        + f"inhand serve --viewer-port 0; {best[2].tool}, {CONNECTIONS} connections, "
        f"{seconds:g} s rounds; 2 cores shared with the load generator"))
