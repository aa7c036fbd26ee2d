"""How good a learned policy's plans are under the simulated truth: plan regret and agreement.

For a (start, goal) pair the learned policy's generated plan s_0 -> ... -> s_L (the policy
order, `planning.generated_chains`) is scored under the truth q* as

    score = prod_t q*(s_{t+1} | s_t, goal) / max_a q*(a | s_t, goal)

(`planning.choice_ratios` of the truth, holds excluded): 1 when every step is one the truth would
most likely take, ties within `planning.TIE_TOLERANCE` included; 0 where the learned policy has
no plan. Over the pairs: plan regret = 1 - mean score, plan agreement = the fraction scoring 1.
Exact chain equality is not the measure: where the truth ties two moves, either is as good.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.planning.table import TIE_TOLERANCE, choice_ratios
from app.model.policy import Policy


@dataclass(frozen=True, slots=True)
class PlanMeasures:
    """Plan regret (1 - mean score) and plan agreement (fraction of pairs scoring 1)."""

    regret: float
    agreement: float


def truth_ratios(truth: Policy) -> NDArray[np.float64]:
    """A one-object truth's choice ratios q*(a | s, goal) / max_a' q*(a' | s, goal), ties -> 1.

    Given the truth (N, N, N), axes state, goal, action; the ratios are (N, N, N), axes goal, state,
    action.
    """
    ratios = choice_ratios(np.swapaxes(truth.q, 0, 1))
    return np.where(ratios >= 1.0 - TIE_TOLERANCE, 1.0, ratios)


def plan_scores(
    chains: NDArray[np.integer], goals: NDArray[np.integer], ratios: NDArray[np.floating]
) -> NDArray[np.float64]:
    """Each chain's score (P,); 0 where a chain does not end at its goal.

    Given chains (P, D + 1) padded with -1, their goals (P,) and the truth's ratios (N, N, N)
    (`truth_ratios`).
    """
    chains = np.asarray(chains, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    here, there = chains[:, :-1], chains[:, 1:]
    moved = there >= 0
    factors = ratios[goals[:, None], np.maximum(here, 0), np.maximum(there, 0)]
    scores = np.prod(np.where(moved, factors, 1.0), axis=1)
    # The padding follows the chain, so its last grasp sits at index (number of moves).
    ends = np.take_along_axis(chains, moved.sum(axis=1, keepdims=True), axis=1)[:, 0]
    return np.where(ends == goals, scores, 0.0)


def plan_measures(
    chains: NDArray[np.integer], goals: NDArray[np.integer], ratios: NDArray[np.floating]
) -> PlanMeasures:
    """Plan regret and agreement of the chains (`plan_scores`) over the pairs.

    Perfect (0, 1) when there is no pair.
    """
    scores = plan_scores(chains, goals, ratios)
    if not scores.size:
        return PlanMeasures(regret=0.0, agreement=1.0)
    return PlanMeasures(regret=float(1.0 - scores.mean()), agreement=float(np.mean(scores == 1.0)))
