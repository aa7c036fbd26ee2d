"""Learning the policy from human demonstrations (III-B.1).

A demonstration is the grasp sequence a subject performed on one object: its first grasp is the
start, its last the goal. Consecutive repeats are holds and collapse. Each transition
g_t -> g_t+1 is one observation of action a_(g_t, g_t+1) in parent set (g_t, goal, object), so a
single demonstration updates several parent sets (paper IV). The counts N_ij feed eq. 17.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


class DemonstrationError(ValueError):
    """A sequence that cannot be a demonstration; the message says what is allowed."""


@dataclass(frozen=True, slots=True)
class Observation:
    """One observed action: in `state` with task `goal`, the subject moved to `action`."""

    state: int
    goal: int
    action: int


def collapse_holds(sequence: Sequence[int]) -> list[int]:
    """Return the sequence with consecutive repeats (holds) collapsed to one grasp."""
    collapsed: list[int] = []
    for grasp in sequence:
        if not collapsed or collapsed[-1] != grasp:
            collapsed.append(grasp)
    return collapsed


def observations(sequence: Sequence[int], horizon: int) -> list[Observation]:
    """Given a demonstrated sequence of grasp indices, return the observations it contributes.

    Raises DemonstrationError unless, after collapsing holds, it has 2 to horizon + 1 grasps,
    a start different from its goal, and reaches the goal only at its end (the goal parent set
    is terminal: leaving the goal and coming back is not a demonstration of reaching it).
    """
    grasps = collapse_holds(sequence)
    if len(grasps) < 2:
        raise DemonstrationError(
            "sequence must contain at least 2 different grasps (start != goal) after collapsing "
            "consecutive repeats"
        )
    if len(grasps) > horizon + 1:
        raise DemonstrationError(
            f"sequence has {len(grasps)} grasps after collapsing consecutive repeats; at most "
            f"{horizon + 1} are allowed (horizon D = {horizon} transitions)"
        )
    goal = grasps[-1]
    if grasps[0] == goal:
        raise DemonstrationError("sequence must start and end on different grasps (start != goal)")
    if goal in grasps[:-1]:
        position = grasps.index(goal)
        raise DemonstrationError(
            f"sequence reaches its goal grasp at position {position + 1} before its end; "
            "a demonstration ends at its first arrival at the goal"
        )
    return [Observation(state=a, goal=goal, action=b) for a, b in zip(grasps, grasps[1:])]


def count_tensor(
    observed: Iterable[tuple[int, Observation]], n_objects: int, n_grasps: int
) -> NDArray[np.int64]:
    """N (M, N, N, N): how many times each action was observed in each parent set.

    Given (object index, observation) pairs; N's axes are object, state, goal, action.
    """
    counts = np.zeros((n_objects, n_grasps, n_grasps, n_grasps), dtype=np.int64)
    rows = [(m, o.state, o.goal, o.action) for m, o in observed]
    if rows:
        index = np.asarray(rows, dtype=np.int64).T
        np.add.at(counts, tuple(index), 1)
    return counts


def novel_observations(
    success: NDArray[np.floating], object_index: int, observed: Iterable[Observation]
) -> list[Observation]:
    """Return the observations whose transition the expert model gives p = 0 for this object.

    An impossible class, or a grasp ruled out for the object. accepted, but worth flagging.
    """
    return [o for o in observed if success[object_index, o.state, o.action] <= 0.0]


def novel_moves(
    success: NDArray[np.floating], object_index: int, sequence: Sequence[int]
) -> list[tuple[int, int]]:
    """The novel transitions a recorded sequence shows: its moves the model gives p = 0.

    Given a sequence of grasp indices: its moves (holds collapsed) that the model gives p = 0 for
    the object, whatever the horizon it was recorded under.
    """
    grasps = collapse_holds(sequence)
    return [(a, b) for a, b in zip(grasps, grasps[1:]) if success[object_index, a, b] <= 0.0]
