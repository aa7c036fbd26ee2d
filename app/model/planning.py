"""Planning grasp sequences with a stochastic policy (paper II-D, IV).

For one (goal, object) the policy is an N x N matrix W[i, j] = q(j | i, goal, object). A plan is a
simple chain start = s_0 -> ... -> s_L = goal with L <= D transitions; its policy probability is
the product of W along it, its success probability the product of P (eq. 13).

The best chain from every start comes out of one max-product dynamic programme with
back-pointers, U_r(i) = max(U_{r-1}(i), max_j W[i, j] U_{r-1}(j)), run over whole stacks of
(goal, object) slices at once (`plan_table`); with weights <= 1 its pointers, taken at the fewest
moves that reach the optimum, always form a simple chain. The k best chains add an exact
best-first search whose admissible bound is U itself. The paper notes (V) that planning is
faster still when "the results are precomputed and stored": a `PlanTable` built with the policy
answers the best chain by lookup and gives the search its bounds; replanning from an
intermediate grasp is a plan from there.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Elements of a (slices, N, N) block processed at once by `plan_table`: 8 MB of float64, small
#: enough to stay in cache (profiled: 3x faster than whole stacks) and to bound temporaries.
_BLOCK_ELEMENTS = 1 << 20


@dataclass(frozen=True, slots=True)
class PlannedSequence:
    """A chain of grasp indices from start to goal and its two probabilities."""

    grasps: tuple[int, ...]
    policy_probability: float
    success_probability: float


@dataclass(frozen=True, slots=True)
class PlanTable:
    """The planning programme of a stack of S (goal, weights) slices, D = horizon.

    goal : (S,) int, the goal of each slice.
    bounds : (S, D, N) float32, U_r(i) for r < D (best product of weights from i to the goal
        within r moves), rounded up so that it stays an admissible bound.
    chains : (S, N, D + 1) int8 (int16 above 127 grasps), the best chain from each start,
        padded with -1 (fewest moves, then lowest grasps, among optimal chains).
    probabilities : (S, N, 2) float64, its policy and success probability (0 where none).
    """

    goal: NDArray[np.int64]
    bounds: NDArray[np.float32]
    chains: NDArray[np.integer]
    probabilities: NDArray[np.float64]

    def best(self, index: int, start: int) -> PlannedSequence | None:
        """The best chain of slice `index` from `start` by lookup; None if there is none."""
        policy, success = self.probabilities[index, start].tolist()
        if policy <= 0.0:
            return None
        chain = self.chains[index, start].tolist()
        if chain[-1] < 0:  # padded: the chain is shorter than the horizon
            chain = chain[: chain.index(-1)]
        return PlannedSequence(tuple(chain), policy, success)


def plan_table(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    goal: NDArray[np.integer],
    horizon: int,
) -> PlanTable:
    """Given a stack of weights (S, N, N) W[s, i, j], success (S, N, N) (a broadcast view is
    fine) and the goal (S,) of each slice, return its PlanTable (weights must be <= 1)."""
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    n_slices, n_grasps, _ = weights.shape
    goal = np.asarray(goal, dtype=np.int64)
    index_type = np.int8 if n_grasps <= 127 else np.int16
    table = PlanTable(
        goal=goal,
        bounds=np.empty((n_slices, horizon, n_grasps), dtype=np.float32),
        chains=np.empty((n_slices, n_grasps, horizon + 1), dtype=index_type),
        probabilities=np.empty((n_slices, n_grasps, 2), dtype=np.float64),
    )
    chunk = max(1, _BLOCK_ELEMENTS // (n_grasps * n_grasps))
    for first in range(0, n_slices, chunk):
        block = slice(first, first + chunk)
        _fill_plan_table(table, block, weights[block], success[block], goal[block], horizon)
    return table


def _fill_plan_table(
    table: PlanTable,
    block: slice,
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    goal: NDArray[np.int64],
    horizon: int,
) -> None:
    """Run the max-product programme with back-pointers on one chunk of slices.

    Plain whole-array operations only: the service plans from single slices, where numpy's
    Python-level helpers (take_along_axis, broadcast_to) cost more than the arithmetic.
    """
    n_slices, n_grasps, _ = weights.shape
    rows = np.arange(n_slices)
    grasps = np.arange(n_grasps)
    moves = np.asarray(weights, dtype=np.float64)
    if moves[:, grasps, grasps].any():  # policies have none; only copy when a hold is weighted
        moves = moves.copy()
        moves[:, grasps, grasps] = 0.0
    value = np.zeros((n_slices, n_grasps))
    value[rows, goal] = 1.0
    levels = np.empty((n_slices, horizon, n_grasps))
    length = np.zeros((n_slices, n_grasps), dtype=np.int8)
    pointer = np.zeros((horizon + 1, n_slices, n_grasps), dtype=np.int64)
    candidates = np.empty_like(moves)
    flat = np.arange(n_slices * n_grasps)
    for remaining in range(1, horizon + 1):
        levels[:, remaining - 1] = value
        if remaining == 1:  # U_0 is the goal's indicator: the only candidate is the goal
            best_next = goal[:, None]
            best = moves[rows, :, goal]
        else:
            np.multiply(moves, value[:, None, :], out=candidates)
            best_next = candidates.argmax(axis=2)
            best = candidates.reshape(-1, n_grasps)[flat, best_next.ravel()].reshape(
                n_slices, n_grasps)
        # Strictly better only: a tie keeps the shorter chain, which keeps chains simple.
        improved = best > value
        improved[rows, goal] = False
        pointer[remaining] = np.where(improved, best_next, pointer[remaining - 1])
        length[improved] = remaining
        value[improved] = best[improved]
    table.bounds[block] = _round_up(levels)
    # Follow the pointers from every start at once; each step uses the level it was set at.
    chains = table.chains[block]
    chains[...] = -1
    current = np.tile(grasps, (n_slices, 1))
    chains[:, :, 0] = current
    level = length.astype(np.int64)
    policy = np.ones((n_slices, n_grasps))
    chance = np.ones((n_slices, n_grasps))
    slice_index = rows[:, None]
    for step in range(1, horizon + 1):
        active = level > 0
        if not active.any():
            break
        following = np.where(active, pointer[level, slice_index, current], current)
        # Left to right, the order the search multiplies in, so both report the same floats.
        policy = np.where(active, policy * moves[slice_index, current, following], policy)
        chance = np.where(active, chance * success[slice_index, current, following], chance)
        current = following
        chains[:, :, step] = np.where(active, current, -1)
        level -= active
    reached = (length > 0) | (grasps[None, :] == goal[:, None])
    table.probabilities[block, :, 0] = np.where(reached, policy, 0.0)
    table.probabilities[block, :, 1] = np.where(reached, chance, 0.0)


def _round_up(values: NDArray[np.float64]) -> NDArray[np.float32]:
    """float32 values never below the float64 ones (an admissible bound stays admissible)."""
    single = values.astype(np.float32)
    return np.where(single < values, np.nextafter(single, np.float32(np.inf)), single)


def best_sequences(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    start: int,
    goal: int,
    horizon: int,
    k: int = 1,
    *,
    table: PlanTable | None = None,
    index: int = 0,
) -> list[PlannedSequence]:
    """Return up to k simple chains start -> goal of at most `horizon` moves with the highest
    product of `weights`, best first (ties: fewer grasps, then lexicographic); [] if none.

    weights : (N, N) q(j | i, goal, object) for this goal and object, entries <= 1.
    success : (N, N) P[object] for the success probability of each chain.
    table : a PlanTable whose slice `index` was built from these weights and this goal (built
        here when not given). start == goal gives the one-grasp chain.
    """
    if k < 1:
        raise ValueError("k must be >= 1")
    if start == goal:
        return [PlannedSequence((start,), 1.0, 1.0)]
    if table is None:
        table = plan_table(np.asarray(weights)[None], np.asarray(success)[None],
                           np.array([goal]), horizon)
        index = 0
    elif table.goal.item(index) != goal or table.bounds.shape[1] != horizon:
        raise ValueError(f"plan table slice {index} is not for goal {goal} and horizon {horizon}")
    best = table.best(index, start)
    if best is None:
        return []
    if k == 1:
        return [best]
    return [best, *_search(weights, success, table.bounds[index], start, goal, k - 1,
                           skip=best.grasps)]


def _search(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    bounds: NDArray[np.float32],
    start: int,
    goal: int,
    k: int,
    skip: tuple[int, ...],
) -> list[PlannedSequence]:
    """Best-first search for the k best simple chains other than `skip`: entries are ordered by
    (probability so far) * (bound on the rest), so chains leave the heap best first.

    Profiled: the cost is Python per heap entry and numpy calls on N-element rows. So the
    successors of a (grasp, moves left) pair are listed once per query, and once k complete
    chains are in the heap the k-th best is a floor below which no prefix is pushed.
    """
    horizon = bounds.shape[0]
    found: list[PlannedSequence] = []
    # Heap entries: (-(probability so far * bound), length, chain, probability so far).
    frontier: list[tuple[float, int, tuple[int, ...], float]] = [(-1.0, 1, (start,), 1.0)]
    complete: list[float] = []  # min-heap of the k best complete chains pushed so far
    floor = 0.0
    listed: dict[tuple[int, int], list[tuple[int, float, float]]] = {}
    pop, push = heapq.heappop, heapq.heappush
    while frontier:
        _, length, chain, probability = pop(frontier)
        here = chain[-1]
        if here == goal:
            if chain != skip:
                steps = zip(chain[:-1], chain[1:], strict=True)
                chance = math.prod(success[a, b] for a, b in steps)
                found.append(PlannedSequence(chain, probability, float(chance)))
                if len(found) == k:
                    break
            continue
        remaining = horizon - length
        if remaining < 0:
            continue
        successors = listed.get((here, remaining))
        if successors is None:
            row = weights[here]
            reach = row * bounds[remaining]
            chosen = reach.nonzero()[0]
            successors = list(zip(chosen.tolist(), row[chosen].tolist(), reach[chosen].tolist(),
                                  strict=True))
            listed[here, remaining] = successors
        # The floor is exact and keys are within rounding of exact: keep near-ties.
        least = floor * (1.0 - 1e-9)
        for nxt, weight, reach_next in successors:
            key = probability * reach_next
            if key < least or nxt in chain:
                continue
            extended = probability * weight
            if nxt == goal:
                key = extended
                if chain + (goal,) != skip:
                    push(complete, extended)
                    if len(complete) > k:
                        pop(complete)
                    if len(complete) == k:
                        floor = complete[0]
                        least = floor * (1.0 - 1e-9)
            push(frontier, (-key, length + 1, chain + (nxt,), extended))
    return found


@dataclass(frozen=True, slots=True)
class SampledSequences:
    """n sampled chains: grasps (n, D + 1) padded with -1 after the end, and whether each
    reached the goal within the horizon."""

    grasps: NDArray[np.int64]
    reached_goal: NDArray[np.bool_]

    def chains(self) -> list[tuple[int, ...]]:
        """Return each sampled chain without its padding."""
        return [tuple(int(g) for g in row if g >= 0) for row in self.grasps]


def sample_sequences(
    weights: NDArray[np.floating],
    start: int,
    goal: int,
    horizon: int,
    n: int,
    rng: np.random.Generator,
) -> SampledSequences:
    """Sample n human-like chains from the stochastic policy (rows of `weights`), all at once.

    A chain stops at the goal, at a grasp whose row has no distribution, or after `horizon`
    moves. weights : (N, N) q(j | i, goal, object).
    """
    moves = np.array(weights, dtype=np.float64)
    np.fill_diagonal(moves, 0.0)
    cumulative = np.cumsum(moves, axis=1)
    totals = cumulative[:, -1]
    grasps = np.full((n, horizon + 1), -1, dtype=np.int64)
    grasps[:, 0] = start
    current = np.full(n, start, dtype=np.int64)
    active = np.full(n, start != goal)
    for step in range(1, horizon + 1):
        active &= totals[current] > 0
        if not active.any():
            break
        draws = rng.random(n) * totals[current]
        rows = cumulative[current]
        chosen = np.minimum((rows <= draws[:, None]).sum(axis=1), moves.shape[1] - 1)
        current = np.where(active, chosen, current)
        grasps[active, step] = current[active]
        active &= current != goal
    return SampledSequences(grasps=grasps, reached_goal=current == goal)
