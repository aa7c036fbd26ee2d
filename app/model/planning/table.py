"""Planning grasp sequences with a stochastic policy (paper II-D, IV).

For one (goal, object) the policy is an N x N matrix W[i, j] = q(j | i, goal, object). A plan is a
simple chain start = s_0 -> ... -> s_L = goal with L <= D transitions. Every chain carries three
numbers: its policy probability (the product of W along it: how likely a human performs it), its
success probability (the product of P, eq. 13) and its choice score, the product over its steps
of W[s_t, s_t+1] / max_j W[s_t, j] (1 when every step is the policy's most probable action).

Plans come in one of three orders (`PlanOrder`):
- "policy" (the paper's generation, II-D: "Using this policy, grasp sequences with highest
  probability of reaching the goal state are generated"): the first chain follows the policy
  from the start, taking at each step the most probable action among those that repeat no grasp
  and can still reach the goal within the transitions left (`generated_chains`); ties go to the
  action whose best completion has the higher success probability, then to the one whose best
  completion the policy itself finds likelier, then to the lower grasp. The
  alternatives after it are the best chains by choice score: how far each strays from the
  policy's choices.
- "success": by the product of P (the robot's chance of success), among the chains the policy
  can produce (W > 0 at every step).
- "likelihood": by the product of W.
Chains tied (TIE_TOLERANCE) on their order's number: the policy's alternatives come surer first,
then likelier under the policy, then shorter; the surest or likeliest chains shorter first, then
by the other product; last lexicographically (`tie_broken`).

The best chain of an order from every start comes out of one max-product dynamic programme with
back-pointers, U_r(i) = max(U_{r-1}(i), max_j R[i, j] U_{r-1}(j)) on the order's ranking weights
R <= 1 (W, P restricted to W > 0, or the choice ratios), run over whole stacks of (goal, object)
slices at once (`plan_table`); with weights <= 1 its pointers, taken at the fewest moves that
reach the optimum, always form a simple chain. The k best chains are exact: each slice lists,
lazily and best first, the simple chains from each grasp to the goal within r < D moves
(`Continuations`, a top-k programme over moves left whose admissible bound is U itself), and a
query merges its start's moves over them (`_search`). The paper notes (V) that planning is
faster still when "the results are precomputed and stored": a `PlanTable` answers the first
chain by lookup and gives the search its bounds; replanning from an intermediate grasp is a plan
from there.
"""

from __future__ import annotations

import heapq
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import compress
from operator import itemgetter
from typing import Literal, NamedTuple, get_args

import numpy as np
from numpy.typing import NDArray

#: Elements of a (slices, N, N) block processed at once by `plan_table`: 8 MB of float64, small
#: enough to stay in cache (profiled: 3x faster than whole stacks) and to bound temporaries.
_BLOCK_ELEMENTS = 1 << 20

#: Relative difference below which two probabilities count as tied (float noise of products
#: taken in different orders); ties are then broken by the stated rules, never by noise.
TIE_TOLERANCE = 1e-9

PlanOrder = Literal["policy", "success", "likelihood"]
#: The orders, the default (the paper's generation) first.
PLAN_ORDERS: tuple[PlanOrder, ...] = get_args(PlanOrder)


class PlannedSequence(NamedTuple):
    """A chain of grasp indices from start to goal: its policy probability (product of q), its
    success probability (product of p, eq. 13) and its choice score (product of q / max q).

    A NamedTuple, immutable like a frozen dataclass at a third of its construction cost
    (measured: 1.1 us against 3.3 us, the k-best queries build one per chain).
    """

    grasps: tuple[int, ...]
    policy_probability: float
    success_probability: float
    choice_score: float


@dataclass(frozen=True, slots=True)
class PlanTable:
    """The planning programme of a stack of S (goal, policy) slices in one order, D = horizon.

    goal : (S,) int, the goal of each slice.
    bounds : (S, D, N) float32, U_r(i) for r < D (best product of the order's ranking weights
        from i to the goal within r moves), rounded up so that it stays an admissible bound.
    chains : (S, N, D + 1) int8 (int16 above 127 grasps), the first chain from each start,
        padded with -1.
    probabilities : (S, N, 3) float64, its policy probability, success probability and choice
        score (all 0 where there is no chain).
    """

    goal: NDArray[np.int64]
    bounds: NDArray[np.float32]
    chains: NDArray[np.integer]
    probabilities: NDArray[np.float64]
    #: (index, start) -> `best`'s answer once read: the arrays never change after the build,
    #: and reading a row into Python objects costs several times the dict lookup.
    _read: dict[tuple[int, int], PlannedSequence | None] = field(
        default_factory=dict, init=False, repr=False, compare=False)

    def best(self, index: int, start: int) -> PlannedSequence | None:
        """The first chain of slice `index` from `start` by lookup; None if there is none."""
        key = (index, start)
        try:
            return self._read[key]
        except KeyError:
            found = self._read[key] = self._row(index, start)
            return found

    def _row(self, index: int, start: int) -> PlannedSequence | None:
        """The first chain of slice `index` from `start`, read from the arrays."""
        policy, success, choice = self.probabilities[index, start].tolist()
        if policy <= 0.0:
            return None
        chain = self.chains[index, start].tolist()
        if chain[-1] < 0:  # padded: the chain is shorter than the horizon
            chain = chain[: chain.index(-1)]
        return PlannedSequence(tuple(chain), policy, success, choice)


def plannable(weights: NDArray[np.floating], success: NDArray[np.floating]) -> NDArray[np.float64]:
    """W (..., N, N) with the moves the model says fail (P = 0) set to 0: no plan takes a step
    that cannot succeed. A move subjects made that the expert called impossible (a novel
    transition) stays in the policy, but is no step of a plan until the expert gives it a
    class (the Expert page's review of novel transitions)."""
    return np.where(np.asarray(success) > 0, weights, 0.0)


def without_holds(weights: NDArray[np.floating]) -> NDArray[np.float64]:
    """A float64 copy of (..., N, N) weights with the diagonal (holds, eq. 8) set to 0."""
    moves = np.array(weights, dtype=np.float64)
    n = moves.shape[-1]
    moves[..., np.arange(n), np.arange(n)] = 0.0
    return moves


def choice_ratios(weights: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given W (..., N, N), return W[i, j] / max_j W[i, j] (rows without a move stay 0): the
    factor by which a step strays from the policy's most probable action."""
    moves = without_holds(weights)
    peak = moves.max(axis=-1, keepdims=True)
    return np.divide(moves, peak, out=np.zeros_like(moves), where=peak > 0)


def ranking_weights(
    order: PlanOrder, weights: NDArray[np.floating], success: NDArray[np.floating]
) -> NDArray[np.float64]:
    """The weights (..., N, N), all <= 1 and 0 on holds, whose chain product an order ranks by."""
    if order == "likelihood":
        return without_holds(weights)
    if order == "success":
        return np.where(without_holds(weights) > 0, success, 0.0)
    if order == "policy":
        return choice_ratios(weights)
    raise ValueError(f"unknown plan order {order!r}; allowed: {', '.join(PLAN_ORDERS)}")


def plan_table(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    goal: NDArray[np.integer],
    horizon: int,
    order: PlanOrder = "policy",
) -> PlanTable:
    """Given a stack of policy slices W (S, N, N), success P (S, N, N) (a broadcast view is
    fine) and the goal (S,) of each slice, return the PlanTable of `order` (W entries <= 1)
    over the `plannable` moves."""
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    n_slices, n_grasps, _ = weights.shape
    goal = np.asarray(goal, dtype=np.int64)
    index_type = np.int8 if n_grasps <= 127 else np.int16
    table = PlanTable(
        goal=goal,
        bounds=np.empty((n_slices, horizon, n_grasps), dtype=np.float32),
        chains=np.empty((n_slices, n_grasps, horizon + 1), dtype=index_type),
        probabilities=np.empty((n_slices, n_grasps, 3), dtype=np.float64),
    )
    # The generation's rows are (slice, start) pairs with (N, N) temporaries each: N times more.
    per_slice = n_grasps ** (3 if order == "policy" else 2)
    chunk = max(1, _BLOCK_ELEMENTS // per_slice)
    for first in range(0, n_slices, chunk):
        block = slice(first, first + chunk)
        pays = np.asarray(success[block], dtype=np.float64)
        moves = without_holds(plannable(weights[block], pays))
        rank = ranking_weights(order, moves, pays)
        levels, pointer, length = _programme(rank, goal[block], horizon)
        table.bounds[block] = _round_up(levels)
        if order == "policy":
            chains = generated_chains(moves, pays, goal[block], horizon)
        else:
            chains = _follow(pointer, length)
        table.chains[block] = chains
        table.probabilities[block] = _chain_scores(chains, goal[block], moves, pays,
                                                   choice_ratios(moves))
    return table


def _programme(
    rank: NDArray[np.float64], goal: NDArray[np.int64], horizon: int
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Run the max-product programme with back-pointers on a stack of ranking weights (S, N, N)
    (holds 0): U_r for r < D (S, D, N), the pointers (D + 1, S, N) and the moves of each best
    chain (S, N).

    Plain whole-array operations only: the service plans from single slices, where numpy's
    Python-level helpers (take_along_axis, broadcast_to) cost more than the arithmetic.
    """
    n_slices, n_grasps, _ = rank.shape
    rows = np.arange(n_slices)
    value = np.zeros((n_slices, n_grasps))
    value[rows, goal] = 1.0
    levels = np.empty((n_slices, horizon, n_grasps))
    length = np.zeros((n_slices, n_grasps), dtype=np.int64)
    pointer = np.zeros((horizon + 1, n_slices, n_grasps), dtype=np.int64)
    candidates = np.empty_like(rank)
    flat = np.arange(n_slices * n_grasps)
    for remaining in range(1, horizon + 1):
        levels[:, remaining - 1] = value
        if remaining == 1:  # U_0 is the goal's indicator: the only candidate is the goal
            best_next = goal[:, None]
            best = rank[rows, :, goal]
        else:
            np.multiply(rank, value[:, None, :], out=candidates)
            best_next = candidates.argmax(axis=2)
            best = candidates.reshape(-1, n_grasps)[flat, best_next.ravel()].reshape(
                n_slices, n_grasps)
        # Strictly better only: a tie keeps the shorter chain, which keeps chains simple.
        improved = best > value
        improved[rows, goal] = False
        pointer[remaining] = np.where(improved, best_next, pointer[remaining - 1])
        length[improved] = remaining
        value[improved] = best[improved]
    return levels, pointer, length


def _follow(pointer: NDArray[np.int64], length: NDArray[np.int64]) -> NDArray[np.int64]:
    """The best chain (S, N, D + 1), padded with -1, from every start at once; each step uses
    the pointer of the level it was set at."""
    horizon = pointer.shape[0] - 1
    n_slices, n_grasps = length.shape
    chains = np.full((n_slices, n_grasps, horizon + 1), -1, dtype=np.int64)
    current = np.tile(np.arange(n_grasps), (n_slices, 1))
    chains[:, :, 0] = current
    level = length.copy()
    slice_index = np.arange(n_slices)[:, None]
    for step in range(1, horizon + 1):
        active = level > 0
        if not active.any():
            break
        current = np.where(active, pointer[level, slice_index, current], current)
        chains[:, :, step] = np.where(active, current, -1)
        level -= active
    return chains


def generated_chains(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    goal: NDArray[np.integer],
    horizon: int,
) -> NDArray[np.int64]:
    """The paper's generation (II-D, eq. 16) from every start of a stack of slices at once.

    weights : (S, N, N) W[s, i, j] = q(j | i, goal_s, object); success : (S, N, N) P.
    From the start, each step takes the most probable action W[current, j] among the grasps j
    that are not yet in the chain and from which the goal can still be reached within the
    transitions left (by moves with W > 0 through grasps not in the chain). Ties (within
    TIE_TOLERANCE) go to the j whose best completion is the surer (P[current, j] times the
    best product of P over such completions), then to the one the policy itself prefers (the
    best product of W over them), then to the lower j. Returns (S, N, D + 1) chains padded with
    -1; a start that cannot reach the goal within D keeps only itself.
    """
    moves = without_holds(weights)
    n_slices, n_grasps, _ = moves.shape
    goal = np.asarray(goal, dtype=np.int64)
    slice_of = np.repeat(np.arange(n_slices), n_grasps)  # one row per (slice, start)
    start = np.tile(np.arange(n_grasps), n_slices)
    target = goal[slice_of]
    paying = np.where(moves > 0, success, 0.0)
    # The best completions ignoring the chain (one programme per slice): exact for every row
    # whose candidates' best completions avoid the chain, the others are computed as they are.
    likely_bound, likely_pointer, _ = _programme(moves, goal, horizon)
    sure_bound, sure_pointer, _ = _programme(paying, goal, horizon)
    chains = np.full((len(start), horizon + 1), -1, dtype=np.int64)
    chains[:, 0] = start
    current = start.copy()
    in_chain = np.zeros((len(start), n_grasps), dtype=bool)
    in_chain[np.arange(len(start)), start] = True
    active = start != target
    for step in range(1, horizon + 1):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        free = ~in_chain[rows]
        here = (slice_of[rows], current[rows])
        count, slices = horizon - step, slice_of[rows]
        likely, sure = likely_bound[slices, count], sure_bound[slices, count]
        movable = (moves[here] > 0) & free
        blocked = (_path_meets(likely_pointer, slices, target[rows], in_chain[rows], count)
                   | _path_meets(sure_pointer, slices, target[rows], in_chain[rows], count))
        detour = np.flatnonzero((movable & (likely > 0) & blocked).any(axis=1))
        if detour.size:
            likely[detour], sure[detour] = _completions(
                moves[slices[detour]], paying[slices[detour]], target[rows[detour]],
                free[detour], count)
        allowed = movable & (likely > 0)
        chosen = _most_probable(allowed, moves[here], success[here] * sure,
                                moves[here] * likely)
        moved = allowed.any(axis=1)
        active[rows[~moved]] = False  # only at the first step: the goal is out of reach
        rows, chosen = rows[moved], chosen[moved]
        chains[rows, step] = chosen
        in_chain[rows, chosen] = True
        current[rows] = chosen
        active[rows] = chosen != target[rows]
    return chains.reshape(n_slices, n_grasps, horizon + 1)


def _path_meets(
    pointer: NDArray[np.int64],
    slices: NDArray[np.int64],
    target: NDArray[np.int64],
    in_chain: NDArray[np.bool_],
    count: int,
) -> NDArray[np.bool_]:
    """Per row r and grasp j (R, N): whether the best walk from j to target[r] within `count`
    moves that the programme's pointers (D + 1, S, N) give passes, after j, through a grasp of
    the row's chain (in_chain (R, N)). Where it does not, the best completion through free
    grasps only is the programme's own value: that walk is among them and none is better."""
    n_rows, n_grasps = in_chain.shape
    current = np.tile(np.arange(n_grasps), (n_rows, 1))
    # Flat offsets: np.take is several times faster than indexing with two arrays here.
    slice_offset = (slices * n_grasps)[:, None]
    row_offset = (np.arange(n_rows) * n_grasps)[:, None]
    flat_pointer = pointer.reshape(pointer.shape[0], -1)
    meets = np.zeros(in_chain.shape, dtype=bool)
    for level in range(count, 0, -1):
        ahead = np.take(flat_pointer[level], slice_offset + current)
        current = np.where(current == target[:, None], current, ahead)
        meets |= np.take(in_chain, row_offset + current)
    return meets


def _completions(
    moves: NDArray[np.float64],
    paying: NDArray[np.float64],
    target: NDArray[np.int64],
    free: NDArray[np.bool_],
    count: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per row r (moves and paying (R, N, N), free (R, N)): the best product of `moves` and the
    best product of `paying` over the completions from each grasp to target[r] within `count`
    moves through free grasps only (max-product programmes; with entries <= 1 the best walk is
    simple). A grasp can complete iff its first value is > 0."""
    n_rows, _ = free.shape
    likely = np.zeros(free.shape)
    likely[np.arange(n_rows), target] = 1.0
    sure = likely.copy()
    for _ in range(count):
        likely = np.maximum(likely, np.where(free, (moves * likely[:, None, :]).max(axis=2), 0.0))
        sure = np.maximum(sure, np.where(free, (paying * sure[:, None, :]).max(axis=2), 0.0))
    return likely, sure


def _most_probable(allowed: NDArray[np.bool_], *keys: NDArray[np.float64]) -> NDArray[np.int64]:
    """Per row, the allowed column of the highest first key; ties (TIE_TOLERANCE) to the higher
    next key, and so on, then to the lower column."""
    tied = allowed
    for key in keys:
        best = np.where(tied, key, -1.0).max(axis=1, keepdims=True)
        tied = tied & (key >= best * (1.0 - TIE_TOLERANCE))
    return tied.argmax(axis=1)


def _chain_scores(
    chains: NDArray[np.integer],
    goal: NDArray[np.int64],
    moves: NDArray[np.float64],
    success: NDArray[np.float64],
    ratios: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(S, N, 3) policy probability, success probability and choice score of chains
    (S, N, D + 1) padded with -1; 0 for a chain that does not end at its slice's goal."""
    n_slices, n_grasps, width = chains.shape
    scores = np.ones((n_slices, n_grasps, 3))
    slice_index = np.arange(n_slices)[:, None]
    last = chains[:, :, 0]
    for step in range(1, width):
        here, there = chains[:, :, step - 1], chains[:, :, step]
        moved = there >= 0
        if not moved.any():
            break
        # Left to right, the order `score_chain` multiplies in, so both report the same floats.
        for column, matrix in enumerate((moves, success, ratios)):
            factor = matrix[slice_index, here, there]
            scores[:, :, column] = np.where(moved, scores[:, :, column] * factor,
                                            scores[:, :, column])
        last = np.where(moved, there, last)
    scores[last != goal[:, None]] = 0.0
    return scores


def _round_up(values: NDArray[np.float64]) -> NDArray[np.float32]:
    """float32 values never below the float64 ones (an admissible bound stays admissible)."""
    single = values.astype(np.float32)
    return np.where(single < values, np.nextafter(single, np.float32(np.inf)), single)


_Move = tuple[float, int, float]
_Factors = tuple[float, float, float]
#: A listed continuation: its product of R (right to left), its grasps, and the W, P and choice
#: ratio factors of its steps (to score a chain that ends with it without reading its rows).
_Continuation = tuple[float, tuple[int, ...], tuple[float, ...], tuple[float, ...],
                      tuple[float, ...]]
#: A search's chain: its first move and the continuation after that move.
_Found = tuple[int, _Continuation]

#: The step factor (of `SliceRows.steps`) whose product each order ranks chains by.
_ORDER_FACTOR: dict[PlanOrder, int] = {"likelihood": 0, "success": 1, "policy": 2}
#: The PlannedSequence field holding that product, and its getter.
_ORDER_COLUMN: dict[PlanOrder, int] = {order: 1 + factor
                                      for order, factor in _ORDER_FACTOR.items()}
_ORDER_VALUE = {order: itemgetter(column) for order, column in _ORDER_COLUMN.items()}

#: The search's floor under the k-th product: the tie rule's (1 - TIE_TOLERANCE) and a margin
#: far above the rounding by which products taken right to left and left to right differ (a
#: few ulps over D factors), so that no chain the rule keeps is missed.
_SEARCH_FLOOR = (1.0 - TIE_TOLERANCE) * (1.0 - 1e-12)


class Children(dict[tuple[int, int], list[_Move]]):
    """(grasp, r) -> the moves from the grasp as (reach, j, R[grasp, j]) with reach =
    R[grasp, j] * U_r(j) > 0, highest reach first, listed on first lookup (a dict: a lookup of
    a listed one costs no Python call)."""

    __slots__ = ("_moves_of", "_levels")

    def __init__(self, moves_of: Callable[[int], dict[int, float]],
                 levels: list[list[float]]) -> None:
        super().__init__()
        self._moves_of, self._levels = moves_of, levels

    def __missing__(self, key: tuple[int, int]) -> list[_Move]:
        grasp, level = key
        bound = self._levels[level]
        found = [(reach, j, weight) for j, weight in self._moves_of(grasp).items()
                 if (reach := weight * bound[j]) > 0]
        found.sort(key=lambda move: -move[0])
        self[key] = found
        return found


class Continuations:
    """The simple chains from each grasp to the goal within r < D moves, best first by the
    product of an order's ranking weights R taken right to left, each listed once a query first
    needs it: the per-slice top-k programme over moves left that every start's search merges.

    listed[r][g] : the chains from g listed so far (`_Continuation`). The chains from g within
    r moves are the moves g -> j followed by a chain from j within r - 1 moves that avoids g, so
    a lazy merge per (g, r) lists them: its heap holds one entry per opened move (its next
    chain that avoids g, keyed by R[g, j] times that chain's product) and the best unopened
    move keyed by its bound R[g, j] U_{r-1}(j) (`children`), which no chain through it exceeds.
    Never r = D: the chains from a start within the whole horizon are a query's answer, which
    each query merges afresh. The lock serialises the merges of the threads sharing a slice.
    """

    __slots__ = ("children", "horizon", "listed", "lock", "_frontier", "_steps")

    def __init__(self, rows: SliceRows, order: PlanOrder, bounds: NDArray[np.float32],
                 goal: int) -> None:
        self.children = Children(lambda grasp: rows.moves(order, grasp), bounds.tolist())
        self._steps = rows.steps
        self.horizon = horizon = bounds.shape[0]
        n_grasps = bounds.shape[1]
        self.listed: list[list[list[_Continuation]]] = [
            [[] for _ in range(n_grasps)] for _ in range(horizon)]
        self._frontier: list[list[list[tuple[float, int, int]] | None]] = [
            [None] * n_grasps for _ in range(horizon)]
        for level in range(horizon):
            self.listed[level][goal].append((1.0, (goal,), (), (), ()))
            self._frontier[level][goal] = []  # the goal's one chain is itself
        self.lock = threading.Lock()

    def extend(self, grasp: int, level: int) -> bool:
        """List the next chain from `grasp` within `level` moves; False if there is none."""
        frontier = self._frontier[level][grasp]
        moves = self.children[grasp, level - 1]
        if frontier is None:
            frontier = self._frontier[level][grasp] = [(-moves[0][0], 0, -1)] if moves else []
        below = self.listed[level - 1]
        while frontier:
            _, taken, position = heapq.heappop(frontier)
            _, j, weight = moves[taken]
            if position < 0:  # the move's bound: open it, and its sibling becomes the next bound
                if taken + 1 < len(moves):
                    heapq.heappush(frontier, (-moves[taken + 1][0], taken + 1, -1))
            listed = below[j]
            after = position + 1
            while after < len(listed) or self.extend(j, level - 1):
                if grasp not in listed[after][1]:
                    heapq.heappush(frontier, (-(weight * listed[after][0]), taken, after))
                    break
                after += 1
            if position >= 0:
                value, chain, ws, ps, cs = listed[position]
                w, p, c = self._steps(grasp)[j]
                self.listed[level][grasp].append(
                    (weight * value, (grasp, *chain), (w, *ws), (p, *ps), (c, *cs)))
                return True
        return False


class SliceRows:
    """The rows of one slice's W and P as Python floats, each row read on first use, and per
    order the chains its k-best queries share (`Continuations`).

    A k-best query touches ~10 of the N rows, and its heap loop works on Python floats: reading
    those rows beats whole N x N numpy passes (`choice_ratios`, `ranking_weights`) per query.
    Every number equals its array counterpart: the same IEEE products and quotients.
    """

    __slots__ = ("_weights", "_success", "_steps", "_moves", "_continuations")

    def __init__(self, weights: NDArray[np.floating], success: NDArray[np.floating]) -> None:
        self._success = np.asarray(success, dtype=np.float64)
        self._weights = plannable(np.asarray(weights, dtype=np.float64), self._success)
        n_grasps = len(self._weights)
        self._steps: list[dict[int, _Factors] | None] = [None] * n_grasps
        self._moves: dict[PlanOrder, list[dict[int, float] | None]] = {
            order: [None] * n_grasps for order in PLAN_ORDERS}
        self._continuations: dict[PlanOrder, Continuations] = {}

    def steps(self, grasp: int) -> dict[int, _Factors]:
        """{j: (W, P, choice ratio)} of the moves j != grasp with W[grasp, j] > 0: the factors
        each of a chain's three numbers takes from the step (the ratio: W over the row's
        largest move, as `choice_ratios`)."""
        found = self._steps[grasp]
        if found is None:
            row = self._weights[grasp].tolist()
            pays = self._success[grasp].tolist()
            # Weights are >= 0: `compress` keeps the nonzero ones, at C speed.
            moves = [j for j in compress(range(len(row)), row) if j != grasp]
            peak = max([row[j] for j in moves], default=0.0)
            found = self._steps[grasp] = {j: (row[j], pays[j], row[j] / peak) for j in moves}
        return found

    def moves(self, order: PlanOrder, grasp: int) -> dict[int, float]:
        """The moves {j: R[grasp, j]} with R > 0 of `ranking_weights(order, W, P)`'s row."""
        listed = self._moves.get(order)
        if listed is None:
            raise ValueError(f"unknown plan order {order!r}; allowed: {', '.join(PLAN_ORDERS)}")
        found = listed[grasp]
        if found is None:
            column = _ORDER_FACTOR[order]
            found = listed[grasp] = {j: factors[column]
                                     for j, factors in self.steps(grasp).items()
                                     if factors[column] > 0}
        return found

    def continuations(self, order: PlanOrder, table: PlanTable, index: int) -> Continuations:
        """The chains of `order` from each (grasp, moves left) to the goal, listed on first use,
        bounded by slice `index` of the order's PlanTable (a slice's rows serve one table per
        order)."""
        found = self._continuations.get(order)
        if found is None:
            found = self._continuations[order] = Continuations(
                self, order, table.bounds[index], table.goal.item(index))
        return found

    def score(self, chain: tuple[int, ...]) -> PlannedSequence:
        """The chain with its policy probability (W), success probability (P) and choice score
        (`choice_ratios` of W), each the product along it, left to right."""
        policy = chance = choice = 1.0
        steps = self._steps  # read inline: the search has listed most of these rows already
        for a, b in zip(chain, chain[1:]):
            factors = (steps[a] or self.steps(a)).get(b)
            if factors is None:  # W = 0 or a hold: choice_ratios gives 0
                factors = (float(self._weights[a, b]), float(self._success[a, b]), 0.0)
            policy *= factors[0]
            chance *= factors[1]
            choice *= factors[2]
        return PlannedSequence(tuple(chain), policy, chance, choice)


def score_chain(
    chain: tuple[int, ...], weights: NDArray[np.floating], success: NDArray[np.floating]
) -> PlannedSequence:
    """`SliceRows.score` of one chain under W (N, N) and P (N, N)."""
    return SliceRows(weights, success).score(chain)


def best_sequences(
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    start: int,
    goal: int,
    horizon: int,
    k: int = 1,
    *,
    order: PlanOrder = "policy",
    table: PlanTable | None = None,
    index: int = 0,
) -> list[PlannedSequence]:
    """Return up to k simple chains start -> goal of at most `horizon` moves in `order`, first
    the table's chain, then the best others by the order's ranking weights (ties: `tie_broken`);
    [] if none.

    weights : (N, N) q(j | i, goal, object) for this goal and object, entries <= 1.
    success : (N, N) P[object] for the success probability of each chain.
    table : a PlanTable of this order whose slice `index` was built from these weights and this
        goal (built here when not given). start == goal gives the one-grasp chain.
    """
    if table is None:
        table = plan_table(np.asarray(weights)[None], np.asarray(success)[None],
                           np.array([goal]), horizon, order)
        index = 0
    elif table.goal.item(index) != goal or table.bounds.shape[1] != horizon:
        raise ValueError(f"plan table slice {index} is not for goal {goal} and horizon {horizon}")
    return planned_sequences(lambda: SliceRows(weights, success), table, index, start, goal, k,
                             order)


def planned_sequences(
    rows: Callable[[], SliceRows], table: PlanTable, index: int, start: int, goal: int, k: int,
    order: PlanOrder,
) -> list[PlannedSequence]:
    """`best_sequences` from the slice's rows (`rows()`, asked for only when k > 1) and its
    PlanTable slice `index` of `order` (for the same weights and goal): what a model that
    keeps both calls per query."""
    if k < 1:
        raise ValueError("k must be >= 1")
    if start == goal:
        return [PlannedSequence((start,), 1.0, 1.0, 1.0)]
    first = table.best(index, start)
    if first is None:
        return []
    if k == 1:
        return [first]
    kept = rows()
    others = _search(kept.continuations(order, table, index), start, k - 1, skip=first.grasps)
    # Scored as `SliceRows.score` does (math.prod multiplies left to right from `start`), from
    # the factors listed with each continuation. The order's own number then decides, by the
    # k-th's tie floor, which others stay.
    first_steps = kept.steps(start)
    scored = []
    for j, (_, chain, ws, ps, cs) in others:
        w, p, c = first_steps[j]
        scored.append(PlannedSequence((start, *chain), math.prod(ws, start=w),
                                      math.prod(ps, start=p), math.prod(cs, start=c)))
    value = _ORDER_VALUE[order]
    scored.sort(key=value, reverse=True)
    if len(scored) >= k:
        tied_with = value(scored[k - 2]) * (1.0 - TIE_TOLERANCE)
        scored = [sequence for sequence in scored if value(sequence) >= tied_with]
    return [first, *tie_broken(scored, order)[:k - 1]]


#: A sequence's tie-break row: the numbers its order compares, key after key (higher first, each
#: within TIE_TOLERANCE), then its grasps (lower first), then the sequence itself.
_TieRow = tuple[float | tuple[int, ...] | PlannedSequence, ...]

#: How ties on an order's own number are broken, key after key, then lexicographically:
#: policy alternatives surer, likelier, shorter; the surest or likeliest chains shorter first
#: (fewer transitions), then by the other product.
_TIE_ROWS: dict[PlanOrder, Callable[[PlannedSequence], _TieRow]] = {
    "policy": lambda s: (s.choice_score, s.success_probability, s.policy_probability,
                         1.0 / len(s.grasps), s.grasps, s),
    "success": lambda s: (s.success_probability, 1.0 / len(s.grasps), s.policy_probability,
                          s.grasps, s),
    "likelihood": lambda s: (s.policy_probability, 1.0 / len(s.grasps),
                             s.success_probability, s.grasps, s),
}


def tie_broken(sequences: list[PlannedSequence], order: PlanOrder) -> list[PlannedSequence]:
    """The sequences best first by their order's number, ties broken by `_TIE_ROWS[order]`,
    so that the order never falls to float noise or to the search's order."""
    column, earlier = _ORDER_COLUMN[order], math.inf
    for sequence in sequences:  # most often best first already and nothing tied: kept as is
        if sequence[column] >= earlier * (1.0 - TIE_TOLERANCE):
            break
        earlier = sequence[column]
    else:
        return sequences
    row = _TIE_ROWS[order]
    return [ranked[-1] for ranked in _tie_sorted([row(s) for s in sequences], 0)]


def _tie_sorted(rows: list[_TieRow], depth: int) -> list[_TieRow]:
    """`rows` sorted by their field `depth` (higher first), each run of values tied with the
    run's first ordered by the next field, the last runs by their grasps (lower first)."""
    if len(rows) < 2:
        return rows
    if depth == len(rows[0]) - 2:
        return sorted(rows, key=itemgetter(depth))
    rows = sorted(rows, key=itemgetter(depth), reverse=True)  # stable, as the ascending sort
    listed: list[_TieRow] = []
    start, count = 0, len(rows)
    while start < count:
        floor = rows[start][depth] * (1.0 - TIE_TOLERANCE)
        end = start + 1
        while end < count and rows[end][depth] >= floor:
            end += 1
        if end - start > 1:
            listed += _tie_sorted(rows[start:end], depth + 1)
        else:
            listed.append(rows[start])
        start = end
    return listed


def _search(
    continuations: Continuations,
    start: int,
    k: int,
    skip: tuple[int, ...],
) -> list[_Found]:
    """The simple chains from `start` other than `skip` whose product of the ranking weights R
    (right to left) is among the k highest or tied with the k-th, best first.

    A chain is a move start -> j and a continuation from j that avoids the start, so the
    search merges the moves' continuations (`Continuations`: per slice, shared by every start)
    best first, as each (grasp, moves left) merges its own, afresh: a query's own answer is
    never kept. A move is opened (its best continuation that avoids the start put on the heap)
    only once its bound R U beats every opened one. The merge stops a hair below the tie
    rule's floor under the k-th (`_SEARCH_FLOOR`), so that chains tied with the k-th by the
    products taken left to right (`SliceRows.score`, the reported numbers) are all returned;
    `planned_sequences` applies the exact rule on those.
    """
    level = continuations.horizon - 1
    moves = continuations.children[start, level]
    below = continuations.listed[level]
    extend = continuations.extend
    rest = skip[1:]
    found: list[_Found] = []
    floor = 0.0
    frontier: list[tuple[float, int, int]] = []  # (-product, move, position in its list)
    opened, count = 0, len(moves)
    with continuations.lock:
        while True:
            if opened < count and (not frontier or moves[opened][0] > -frontier[0][0]):
                taken, position = opened, 0
                opened += 1
                if moves[taken][0] < floor:
                    opened = count  # the moves come highest bound first: none can reach it
                    continue
            elif frontier:
                negative, taken, position = heapq.heappop(frontier)
                if -negative < floor:
                    break
                j = moves[taken][1]
                found.append((j, below[j][position]))
                if len(found) == k:
                    floor = -negative * _SEARCH_FLOOR
                position += 1
            else:
                break
            _, j, weight = moves[taken]
            listed = below[j]
            while position < len(listed) or extend(j, level):  # the move's next chain
                chain = listed[position][1]
                if start not in chain and chain != rest:
                    heapq.heappush(frontier, (-(weight * listed[position][0]), taken, position))
                    break
                position += 1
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


#: The PlannedSequence number each order ranks chains by.
_ORDER_SCORE = {"policy": "choice_score", "success": "success_probability",
                "likelihood": "policy_probability"}


def ranked_samples(
    sampled: SampledSequences,
    weights: NDArray[np.floating],
    success: NDArray[np.floating],
    order: PlanOrder,
) -> list[tuple[int, ...]]:
    """The sampled chains sorted by an order's score, highest first, those that reached the
    goal before the others; equal scores keep the order they were drawn in."""
    rows = SliceRows(weights, success)
    chains = sampled.chains()
    score = _ORDER_SCORE[order]

    def key(index: int) -> tuple[bool, float]:
        if not sampled.reached_goal[index]:
            return True, 0.0
        return False, -getattr(rows.score(chains[index]), score)

    return [chains[index] for index in sorted(range(len(chains)), key=key)]
