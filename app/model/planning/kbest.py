"""The k best grasp sequences of an order, exact, over a `PlanTable`'s bounds (paper II-D).

The k best chains are exact: each slice lists,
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
from itertools import compress
from operator import itemgetter

import numpy as np
from numpy.typing import NDArray

from app.model.planning.table import (
    PLAN_ORDERS,
    TIE_TOLERANCE,
    PlannedSequence,
    PlanOrder,
    PlanTable,
    plan_table,
    plannable,
)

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
    """(grasp, r) -> the moves from the grasp that can still reach the goal, highest reach first.

    Each move is (reach, j, R[grasp, j]) with reach = R[grasp, j] * U_r(j) > 0, listed on first
    lookup (a dict: a lookup of a listed one costs no Python call).
    """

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
    """The simple chains from each grasp to the goal within r < D moves, best first, listed lazily.

    Best by the product of an order's ranking weights R taken right to left, each listed once a
    query first needs it: the per-slice top-k programme over moves left that every start's search
    merges.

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
    """The rows of one slice's W and P as Python floats, read on first use, and the shared chains.

    Each row is read on first use; per order, the chains its k-best queries share (`Continuations`).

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
        """{j: (W, P, choice ratio)} of the moves j != grasp with W[grasp, j] > 0.

        The factors each of a chain's three numbers takes from the step (the ratio: W over
        the row's largest move, as `choice_ratios`).
        """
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
        """The chains of `order` from each (grasp, moves left) to the goal, listed on first use.

        Bounded by slice `index` of the order's PlanTable (a slice's rows serve one table per
        order).
        """
        found = self._continuations.get(order)
        if found is None:
            found = self._continuations[order] = Continuations(
                self, order, table.bounds[index], table.goal.item(index))
        return found

    def score(self, chain: tuple[int, ...]) -> PlannedSequence:
        """A chain with its policy probability W, success probability P and choice score.

        The choice score is `choice_ratios` of W; each is the product along the chain, left to
        right.
        """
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
    """Up to k simple chains start -> goal of at most `horizon` moves in `order`; [] if none.

    First the table's chain, then the best others by the order's ranking weights (ties:
    `tie_broken`).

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
    """`best_sequences` as a model that keeps a slice's rows and its PlanTable slice calls it.

    The rows (`rows()`) are asked for only when k > 1; `index` is the PlanTable slice of `order` for
    the same weights and goal.
    """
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
    """The sequences best first by their order's number, ties broken by `_TIE_ROWS[order]`.

    So the order never falls to float noise or to the search's order.
    """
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
    """`rows` sorted by their field `depth` (higher first), ties by the next fields, then grasps.

    Each run of values tied with the run's first is ordered by the next field, the last runs by
    their grasps (lower first).
    """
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
    """The simple chains from `start` other than `skip` among the k best by R, best first.

    Best by the product of the ranking weights R (right to left): among the k highest or tied with
    the k-th.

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
