"""How the plan orders compare on a lab: is the first sequence the surest one? (II-D)

The paper says its policy generates "grasp sequences with highest probability of reaching the
goal state". For every (object, start, goal) with a plan, this compares the success probability
(eq. 13) of each order's first sequence with the best achievable within D, which is the first
sequence of the success order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.lab import LabModel, PolicyName
from app.model.planning.table import PLAN_ORDERS, TIE_TOLERANCE, PlanOrder, plan_table
from app.model.policy import ParentSetStatus


@dataclass(frozen=True, slots=True)
class OrderComparison:
    """One order over the `triples` (object, start, goal) that have a plan.

    surest : the fraction whose first sequence is as sure to succeed as the best within D;
    median_ratio, worst_ratio : of its success probability to that best;
    mean_transitions : the mean length of the first sequence, in transitions;
    same_as_policy : the fraction whose first sequence is the policy order's.
    """

    order: PlanOrder
    triples: int
    surest: float
    median_ratio: float
    worst_ratio: float
    mean_transitions: float
    same_as_policy: float


def first_plans(
    model: LabModel, name: PolicyName, order: PlanOrder, object_index: int
) -> tuple[NDArray[np.integer], NDArray[np.float64]]:
    """An object's first sequence from every start to every goal in an order.

    Chains (goal, start, D + 1) padded with -1 and their probabilities (goal, start, 3).
    """
    policy = model.object_policy(name, object_index)
    n = model.n_grasps
    goals = np.arange(n)
    table = plan_table(np.swapaxes(policy.q, 0, 1), np.broadcast_to(
        model.success[object_index], (n, n, n)), goals, model.horizon, order)
    return table.chains, table.probabilities


def compare_plan_orders(model: LabModel, name: PolicyName) -> list[OrderComparison]:
    """Compare every order's first sequence with the surest over all decided (object, start, goal).

    Decided: a plan exists.
    """
    chains: dict[str, list[NDArray[np.integer]]] = {order: [] for order in PLAN_ORDERS}
    success: dict[str, list[NDArray[np.float64]]] = {order: [] for order in PLAN_ORDERS}
    planned: list[NDArray[np.bool_]] = []
    for m in range(model.n_objects):
        status = model.object_policy(name, m).status  # (state, goal)
        planned.append((status == ParentSetStatus.DECIDED).T)  # (goal, start)
        for order in PLAN_ORDERS:
            found, probabilities = first_plans(model, name, order, m)
            chains[order].append(found)
            success[order].append(probabilities[..., 1])
    mask = np.concatenate(planned)
    best = np.concatenate(success["success"])[mask]
    policy_chains = np.concatenate(chains["policy"])[mask]
    comparisons = []
    for order in PLAN_ORDERS:
        found = np.concatenate(chains[order])[mask]
        chance = np.concatenate(success[order])[mask]
        ratio = np.divide(chance, best, out=np.ones_like(chance), where=best > 0)
        comparisons.append(OrderComparison(
            order=order,
            triples=int(mask.sum()),
            surest=float(np.mean(ratio >= 1.0 - TIE_TOLERANCE)) if ratio.size else 1.0,
            median_ratio=float(np.median(ratio)) if ratio.size else 1.0,
            worst_ratio=float(ratio.min()) if ratio.size else 1.0,
            mean_transitions=float(np.mean((found >= 0).sum(axis=1) - 1)) if ratio.size else 0.0,
            same_as_policy=float(np.mean(np.all(found == policy_chains, axis=1)))
            if ratio.size else 1.0,
        ))
    return comparisons
