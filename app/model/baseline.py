"""The paper's own procedure, written straightforwardly: slow, obviously correct.

III-A.2: "For every set of parents (S_t, T, O), we try every feasible chain of actions (13), and
compute the Q". These loops over parent sets and chains are the oracle the vectorised model is
tested against and the baseline the benchmarks measure it against. Never use them in a service.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from app.model.policy import ParentSetStatus


def chains(n_grasps: int, start: int, goal: int, max_moves: int) -> list[tuple[int, ...]]:
    """Every simple chain start -> ... -> goal with 1..max_moves moves, visiting goal once."""
    middle = [g for g in range(n_grasps) if g not in (start, goal)]
    found = []
    for moves in range(1, max_moves + 1):
        for inner in itertools.permutations(middle, moves - 1):
            found.append((start, *inner, goal))
    return found


def chain_product(matrix: NDArray[np.floating], chain: tuple[int, ...]) -> float:
    """Product of matrix[a, b] along the chain (eq. 13 when matrix is P)."""
    return math.prod(float(matrix[a, b]) for a, b in zip(chain, chain[1:]))


def best_chain_value(success: NDArray[np.floating], start: int, goal: int, max_moves: int) -> float:
    """max over feasible chains of the product of p: V_{max_moves}(start -> goal) (eq. 13)."""
    if start == goal:
        return 1.0
    candidates = chains(success.shape[0], start, goal, max_moves)
    return max((chain_product(success, c) for c in candidates), default=0.0)


def action_values(success: NDArray[np.floating], horizon: int) -> NDArray[np.float64]:
    """Q[m, i, f, j] = p_ijm * V_{D-1}(j -> f) by enumerating chains for every parent set."""
    n_objects, n_grasps, _ = success.shape
    q = np.zeros((n_objects, n_grasps, n_grasps, n_grasps))
    for m, i, f, j in itertools.product(range(n_objects), *[range(n_grasps)] * 3):
        if j != i:
            q[m, i, f, j] = success[m, i, j] * best_chain_value(success[m], j, f, horizon - 1)
    return q


def initial_policy(
    success: NDArray[np.floating], horizon: int
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """q0 and parent-set status by normalising Q over actions, one parent set at a time (eq. 16)."""
    value = action_values(success, horizon)
    n_objects, n_grasps = success.shape[:2]
    q = np.zeros_like(value)
    status = np.zeros((n_objects, n_grasps, n_grasps), dtype=np.int8)
    for m, i, f in itertools.product(range(n_objects), range(n_grasps), range(n_grasps)):
        total = value[m, i, f].sum()
        if i == f:
            status[m, i, f] = ParentSetStatus.TERMINAL
        elif total == 0:
            status[m, i, f] = ParentSetStatus.UNREACHABLE
        else:
            status[m, i, f] = ParentSetStatus.DECIDED
            q[m, i, f] = value[m, i, f] / total
    return q, status


def generated_chain(
    weights: NDArray[np.floating], success: NDArray[np.floating], start: int, goal: int,
    horizon: int, tie: float = 1e-9,
) -> tuple[int, ...] | None:
    """The paper's generation (II-D) step by step over the moves with P > 0.

    The most probable next grasp not yet in the chain from which some chain of moves with W > 0
    through new grasps reaches the goal in the moves left; ties to the higher P of the move
    times the best success of such a rest, then to the higher W of the move times the best
    W-product of such a rest, then to the lower grasp. None when the goal is out of reach.
    """
    weights = np.where(np.asarray(success) > 0, weights, 0.0)
    n_grasps = weights.shape[0]
    chain: tuple[int, ...] = (start,)
    while chain[-1] != goal:
        here, left = chain[-1], horizon - (len(chain) - 1)
        options = []
        for j in range(n_grasps):
            if j in chain or weights[here, j] <= 0:
                continue
            if j == goal:
                rests = [(goal,)]
            else:
                rests = [c for c in positive_chains(weights, j, goal, left - 1)
                         if not set(c) & set(chain)]
            if rests:
                move = float(weights[here, j])
                options.append((j, move,
                                float(success[here, j]) * max(chain_product(success, c)
                                                              for c in rests),
                                move * max(chain_product(weights, c) for c in rests)))
        if not options:
            return None
        for key in (1, 2, 3):
            top = max(o[key] for o in options)
            options = [o for o in options if o[key] >= top * (1 - tie)]
        chain += (min(o[0] for o in options),)
    return chain


def choice_score(weights: NDArray[np.floating], chain: tuple[int, ...]) -> float:
    """Product over the chain's steps of W[a, b] / max over moves c != a of W[a, c]."""
    score = 1.0
    for a, b in zip(chain, chain[1:]):
        score *= float(weights[a, b]) / max(float(weights[a, c]) for c in range(len(weights))
                                            if c != a)
    return score


def positive_chains(
    weights: NDArray[np.floating], start: int, goal: int, max_moves: int
) -> list[tuple[int, ...]]:
    """Every simple chain start -> ...

    -> goal of 1..max_moves moves with W > 0 at each step (depth-first: the same set as
    filtering `chains`, affordable at N = 33).
    """
    found: list[tuple[int, ...]] = []
    moves = [np.flatnonzero(row > 0).tolist() for row in np.asarray(weights)]

    def extend(chain: tuple[int, ...]) -> None:
        if len(chain) > max_moves:
            return
        for nxt in moves[chain[-1]]:
            if nxt not in chain:
                if nxt == goal:
                    found.append((*chain, goal))
                else:
                    extend((*chain, nxt))

    if start != goal:
        extend((start,))
    return found


def ordered_chains(
    weights: NDArray[np.floating], success: NDArray[np.floating], start: int, goal: int,
    horizon: int, order: str,
) -> list[tuple[int, ...]]:
    """Every chain with W > 0 and P > 0 at each step, in the order a plan lists them.

    No plan takes a move that fails. "policy": the generated chain, then by choice score; "success":
    by the product of P; "likelihood": by the product of W. Chains whose number is within a relative
    1e-9 of the best of their run are tied: for "policy" surer first, then likelier, then shorter;
    otherwise shorter, then by the other product; last lexicographically.
    """
    if start == goal:
        return [(start,)]
    weights = np.where(np.asarray(success) > 0, weights, 0.0)
    found = positive_chains(weights, start, goal, horizon)
    score = {"policy": lambda c: choice_score(weights, c),
             "success": lambda c: chain_product(success, c),
             "likelihood": lambda c: chain_product(weights, c)}[order]
    surer, likelier = (lambda c: chain_product(success, c)), (lambda c: chain_product(weights, c))
    shorter = lambda c: 1.0 / len(c)  # noqa: E731
    keys = {"policy": [score, surer, likelier, shorter], "success": [score, shorter, likelier],
            "likelihood": [score, shorter, surer]}[order]
    ranked = _ranked([c for c in found if score(c) > 0], keys)
    if order != "policy":
        return ranked
    first = generated_chain(weights, success, start, goal, horizon)
    return [] if first is None else [first, *(c for c in ranked if c != first)]


def _ranked(found: list[tuple[int, ...]], keys: list) -> list[tuple[int, ...]]:
    """Chains by the first key, higher first.

    Values within a relative 1e-9 of the first of their run are tied and ordered by the next
    key; the last ties lexicographically.
    """
    if not keys:
        return sorted(found)
    ordered = sorted(found, key=keys[0], reverse=True)
    runs: list[list[tuple[int, ...]]] = []
    top = math.inf
    for chain in ordered:
        if keys[0](chain) < top * (1 - 1e-9):
            top = keys[0](chain)
            runs.append([])
        runs[-1].append(chain)
    return [chain for run in runs for chain in _ranked(run, keys[1:])]
