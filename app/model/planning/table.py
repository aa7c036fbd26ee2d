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
reach the optimum, always form a simple chain.
The k best chains (`kbest`) and sampled chains (`sampling`) are built on this table.
"""

from __future__ import annotations

from dataclasses import dataclass, field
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
    """A chain of grasp indices from start to goal.

    Its policy probability (product of q), its success probability (product of p, eq. 13) and
    its choice score (product of q / max q).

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
    """W (..., N, N) with the moves the model says fail (P = 0) set to 0.

    No plan takes a step that cannot succeed. A move subjects made that the expert called
    impossible (a novel transition) stays in the policy, but is no step of a plan until the
    expert gives it a class (the Expert page's review of novel transitions).
    """
    return np.where(np.asarray(success) > 0, weights, 0.0)


def without_holds(weights: NDArray[np.floating]) -> NDArray[np.float64]:
    """A float64 copy of (..., N, N) weights with the diagonal (holds, eq. 8) set to 0."""
    moves = np.array(weights, dtype=np.float64)
    n = moves.shape[-1]
    moves[..., np.arange(n), np.arange(n)] = 0.0
    return moves


def choice_ratios(weights: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given W (..., N, N), return W[i, j] / max_j W[i, j] (rows without a move stay 0).

    The factor by which a step strays from the policy's most probable action.
    """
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
    """The PlanTable of `order` over the `plannable` moves of a stack of policy slices.

    Given a stack of policy slices W (S, N, N) (W entries <= 1), success P (S, N, N) (a broadcast
    view is fine) and the goal (S,) of each slice.
    """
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
    """Run the max-product programme with back-pointers on a stack of ranking weights (S, N, N).

    Holds weigh 0. Returns U_r for r < D (S, D, N), the pointers (D + 1, S, N) and the moves of each
    best chain (S, N).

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
    """The best chain (S, N, D + 1), padded with -1, from every start at once.

    Each step uses the pointer of the level it was set at.
    """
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
    """Per row r and grasp j (R, N): whether j's best walk to target[r] meets the row's chain.

    The walk is the best from j to target[r] within `count` moves that the programme's pointers
    (D + 1, S, N) give; it meets the chain if it passes, after j, through a grasp of the row's
    chain (in_chain (R, N)). Where it does not, the best completion through free grasps only is the
    programme's own value: that walk is among them and none is better.
    """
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
    """Per row r (moves and paying (R, N, N), free (R, N)).

    The best product of `moves` and the best product of `paying` over the completions from each
    grasp to target[r] within `count` moves through free grasps only (max-product programmes;
    with entries <= 1 the best walk is simple). A grasp can complete iff its first value is > 0.
    """
    n_rows, _ = free.shape
    likely = np.zeros(free.shape)
    likely[np.arange(n_rows), target] = 1.0
    sure = likely.copy()
    for _ in range(count):
        likely = np.maximum(likely, np.where(free, (moves * likely[:, None, :]).max(axis=2), 0.0))
        sure = np.maximum(sure, np.where(free, (paying * sure[:, None, :]).max(axis=2), 0.0))
    return likely, sure


def _most_probable(allowed: NDArray[np.bool_], *keys: NDArray[np.float64]) -> NDArray[np.int64]:
    """Per row, the allowed column of the highest first key.

    Ties (TIE_TOLERANCE) to the higher next key, and so on, then to the lower column.
    """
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
    """(S, N, 3) policy probability, success probability and choice score of chains.

    The chains are (S, N, D + 1) padded with -1; 0 for a chain that does not end at its slice's
    goal.
    """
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
