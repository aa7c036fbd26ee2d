"""Part 2: planning one (start, goal, object) query in process, against networkx.

The usual alternative is a shortest path on -log weights: networkx's Dijkstra for the best
sequence, `shortest_simple_paths` (Yen) for the k best. Both sides answer the same question with
the same output, a chain with its policy and success probabilities, ranked by likelihood (the
product of the weights: `order="likelihood"`; the default order is the policy's own generation,
which a shortest path does not compute), from structures built in
advance (ours: the lab model with its plan tables, and for the k best the slice rows the model
keeps from a slice's first k-best query, filled here by the pass that checks the answers;
networkx: one graph per (object, goal) for -log q, one per object for -log p; their build times
are reported beside).

Fairness: our planner allows at most D moves (II-A) and networkx knows no horizon. The best
sequences must agree wherever networkx's best path has at most D moves (asserted; elsewhere ours
can only be worse, also asserted); for the k best, networkx's paths are filtered to at most D
moves, as a user would, and the k probabilities must agree (asserted, chains where unique).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from app.model.lab import LabModel
from app.model.planning.kbest import best_sequences, score_chain
from app.model.planning.table import PlannedSequence, PlanTable, plan_table
from app.model.policy import ParentSetStatus
from bench.harness import Figure, Report, best_time, speedup
from bench.models import benchmark_lab
from bench.policy_build import build

SECTION = "planning"
K_BEST = 5
#: Paths networkx's Yen may yield per query before we stop waiting for k short enough ones.
_YEN_PATH_LIMIT = 500

Query = tuple[int, int, int]  # object, start, goal


@dataclass(frozen=True, slots=True)
class Graphs:
    """networkx graphs with weight -log w: per (object, goal) for q, per object for p."""

    policy: dict[tuple[int, int], nx.DiGraph]
    success: dict[int, nx.DiGraph]


def run(report: Report, *, quick: bool) -> None:
    """Best and k best, on q and on p, ours against networkx, on the benchmark lab."""
    lab = benchmark_lab()
    model = build(lab)
    queries = decided_queries(model, 300 if quick else 1000)
    repeat = 5 if quick else 11
    q0 = model.prior.q
    graphs, graph_seconds = _timed(lambda: _graphs(model, q0, queries))
    success_plans, table_seconds = _timed(lambda: _success_table(model))
    report.series["planning_setup_seconds"] = {
        "networkx_graphs": graph_seconds, "success_plan_table": table_seconds,
        "queries": len(queries)}
    horizon = model.horizon

    def ours_q(k: int) -> Callable[[Query], list[PlannedSequence]]:
        return lambda query: model.plan("initial", query[0], query[1], query[2], k,
                                        "likelihood")

    def ours_p(query: Query) -> list[PlannedSequence]:
        m, start, goal = query
        return best_sequences(model.success[m], model.success[m], start, goal, horizon,
                              order="likelihood", table=success_plans,
                              index=m * model.n_grasps + goal)

    def cold_q(k: int) -> Callable[[Query], list[PlannedSequence]]:
        return lambda query: best_sequences(q0[query[0], :, query[2], :],
                                            model.success[query[0]], query[1], query[2],
                                            horizon, k, order="likelihood")

    def networkx_q(query: Query) -> list[PlannedSequence]:
        m, start, goal = query
        path = nx.dijkstra_path(graphs.policy[m, goal], start, goal)
        return [_sequence(path, q0[m, :, goal, :], model.success[m])]

    def networkx_p(query: Query) -> list[PlannedSequence]:
        m, start, goal = query
        path = nx.dijkstra_path(graphs.success[m], start, goal)
        return [_sequence(path, model.success[m], model.success[m])]

    def networkx_k(query: Query) -> list[PlannedSequence]:
        m, start, goal = query
        paths = nx.shortest_simple_paths(graphs.policy[m, goal], start, goal, weight="weight")
        short = (p for p in itertools.islice(paths, _YEN_PATH_LIMIT) if len(p) <= horizon + 1)
        return [_sequence(p, q0[m, :, goal, :], model.success[m])
                for p in itertools.islice(short, K_BEST)]

    best = _compare_best(queries, ours_q(1), networkx_q, horizon, "q")
    best_p = _compare_best(queries, ours_p, networkx_p, horizon, "p")
    k_queries = _compare_k_best(queries, ours_q(K_BEST), networkx_k)
    rows = [
        ("best sequence on q vs networkx Dijkstra -log q", queries, ours_q(1), networkx_q, 20.0,
         best),
        ("best sequence on p vs networkx Dijkstra -log p", queries, ours_p, networkx_p, 20.0,
         best_p),
        (f"k={K_BEST} best on q vs networkx shortest_simple_paths", k_queries, ours_q(K_BEST),
         networkx_k, 20.0, f"{len(k_queries)} queries with {K_BEST} chains within D"),
        ("best on q, no plan table (cold) vs networkx", queries, cold_q(1), networkx_q, None,
         "ours computes the slice's programme per query"),
        (f"k={K_BEST} best on q, no plan table vs networkx", k_queries, cold_q(K_BEST),
         networkx_k, None, "ours computes the slice's programme per query"),
    ]
    for name, chosen, ours, theirs, target, note in rows:
        ours_seconds, theirs_seconds = _paired(ours, theirs, chosen, repeat)
        report.add(Figure(SECTION, name, ours_seconds * 1e6, theirs_seconds * 1e6, "us/query",
                          speedup(theirs_seconds, ours_seconds), target, note))


def _timed(build_it: Callable[[], object]) -> tuple[object, float]:
    """The result of `build_it` and the seconds it took."""
    began = time.perf_counter()
    result = build_it()
    return result, time.perf_counter() - began


def decided_queries(model: LabModel, count: int) -> list[Query]:
    """Random (object, start, goal) with a chain within D under q0 (others plan nothing)."""
    decided = np.argwhere(model.prior_status == ParentSetStatus.DECIDED)
    rng = np.random.default_rng(62)
    picked = decided[rng.choice(len(decided), size=min(count, len(decided)), replace=False)]
    return [(int(m), int(start), int(goal)) for m, start, goal in picked]


def _graphs(model: LabModel, q0: NDArray[np.float64], queries: Sequence[Query]) -> Graphs:
    """The graphs a networkx user builds: edges i -> j of weight -log w for w > 0."""
    policy = {(m, goal): _graph(q0[m, :, goal, :]) for m, _, goal in queries}
    success = {m: _graph(model.success[m]) for m in range(model.n_objects)}
    return Graphs(policy, success)


def _graph(weights: NDArray[np.float64]) -> nx.DiGraph:
    graph = nx.DiGraph()
    graph.add_nodes_from(range(weights.shape[0]))
    sources, targets = np.nonzero(weights > 0)
    graph.add_weighted_edges_from((int(i), int(j), -math.log(weights[i, j]))
                                  for i, j in zip(sources, targets, strict=True) if i != j)
    return graph


def _success_table(model: LabModel) -> PlanTable:
    """Our plan table for p: every (object, goal) slice of P (the planner on success alone)."""
    n = model.n_grasps
    slices = np.repeat(model.success, n, axis=0)
    return plan_table(slices, slices, np.tile(np.arange(n), model.n_objects), model.horizon,
                      "likelihood")


def _sequence(path: Sequence[int], weights: NDArray[np.float64],
              success: NDArray[np.float64]) -> PlannedSequence:
    """A networkx path with the same numbers our planner reports."""
    return score_chain(tuple(int(g) for g in path), weights, success)


def _paired(
    ours: Callable[[Query], object], theirs: Callable[[Query], object],
    queries: Sequence[Query], repeat: int,
) -> tuple[float, float]:
    """Seconds per query of each side: rounds alternate between them, so that load from
    elsewhere on the machine falls on both alike, and each keeps its best round. A round runs
    its side's pass over the queries as often as makes it last >= 20 ms (timeit's rule), so
    that a side answering in a microsecond is not timed by one pass of a fraction of one."""
    sides = [lambda plan=plan: [plan(query) for query in queries] for plan in (ours, theirs)]
    passes = [_passes_for(side, ROUND_SECONDS) for side in sides]
    best = [float("inf"), float("inf")]
    for _ in range(repeat):
        for index, side in enumerate(sides):
            seconds = best_time(side, repeat=1, number=passes[index])
            best[index] = min(best[index], seconds / len(queries))
    return best[0], best[1]


#: The least a timed round lasts (timeit's autorange uses 0.2 s; rounds here alternate).
ROUND_SECONDS = 0.02


def _passes_for(run: Callable[[], object], seconds: float) -> int:
    """How many calls of `run` take at least `seconds` (1, 2, 5, 10, 20, ... as timeit)."""
    for passes in (1, 2, 5, 10, 20, 50, 100, 200, 500):
        began = time.perf_counter()
        for _ in range(passes):
            run()
        if time.perf_counter() - began >= seconds:
            return passes
    return passes


def _compare_best(
    queries: Sequence[Query],
    ours: Callable[[Query], list[PlannedSequence]],
    theirs: Callable[[Query], list[PlannedSequence]],
    horizon: int,
    weights: str,
) -> str:
    """Assert the same best sequence where comparable; return a note of what was compared."""
    same_chain = longer = 0
    for query in queries:
        [mine], [path] = ours(query), theirs(query)
        if len(path.grasps) - 1 > horizon:  # networkx found a better chain beyond D moves
            assert mine.policy_probability <= path.policy_probability * (1 + 1e-12), query
            longer += 1
            continue
        assert math.isclose(mine.policy_probability, path.policy_probability, rel_tol=1e-9), (
            query, mine, path)
        same_chain += mine.grasps == path.grasps
    compared = len(queries) - longer
    return (f"same best probability on all {compared} comparable queries "
            f"(same chain on {same_chain}, the rest ties); {longer} had a better path on "
            f"{weights} beyond D moves")


def _compare_k_best(
    queries: Sequence[Query],
    ours: Callable[[Query], list[PlannedSequence]],
    theirs: Callable[[Query], list[PlannedSequence]],
) -> list[Query]:
    """Assert the same k best probabilities; return the queries with k chains on both sides."""
    comparable = []
    for query in queries:
        mine = ours(query)
        if len(mine) < K_BEST:
            continue
        paths = theirs(query)
        if len(paths) < K_BEST:  # Yen ran out of patience before k short paths
            continue
        mine_p = [s.policy_probability for s in mine]
        their_p = [s.policy_probability for s in paths]
        assert np.allclose(mine_p, their_p, rtol=1e-9, atol=0), (query, mine, paths)
        comparable.append(query)
    return comparable
