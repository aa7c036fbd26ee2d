"""Checks of planned sequences against the enumeration of every chain (app.model.baseline)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.testing import assert_allclose

from app.model import baseline
from app.model.planning.table import PlannedSequence


def order_score(order: str, weights: np.ndarray, success: np.ndarray,
                chain: tuple[int, ...]) -> float:
    """The number an order ranks a chain by, from the enumeration's own products."""
    if order == "policy":
        return baseline.choice_score(weights, chain)
    return baseline.chain_product(success if order == "success" else weights, chain)


def assert_plans_match_enumeration(
    planned: Sequence[PlannedSequence], weights: np.ndarray, success: np.ndarray, start: int,
    goal: int, horizon: int, k: int, order: str,
) -> None:
    """The plans are the first k chains of `baseline.ordered_chains` (the first of "success" and
    "likelihood" any chain tied with the best), each simple, within the horizon and carrying
    its own three products (the choice score among the moves that can succeed)."""
    weights = np.where(success > 0, weights, 0.0)
    every = baseline.ordered_chains(weights, success, start, goal, horizon, order)
    expected = every[:k]
    assert len(planned) == len(expected)
    if not expected:
        return
    for s in planned:
        assert s.grasps[0] == start and s.grasps[-1] == goal
        assert len(set(s.grasps)) == len(s.grasps) <= horizon + 1
        if len(s.grasps) > 1:
            assert_allclose(s.policy_probability, baseline.chain_product(weights, s.grasps),
                            rtol=1e-9)
            assert_allclose(s.success_probability, baseline.chain_product(success, s.grasps),
                            rtol=1e-9)
            assert_allclose(s.choice_score, baseline.choice_score(weights, s.grasps), rtol=1e-9)
    if order == "policy":
        assert planned[0].grasps == expected[0]
        planned, expected = planned[1:], expected[1:]
    else:  # the table's first is one of the chains tied with the best
        scores = [order_score(order, weights, success, c) for c in expected]
        assert_allclose(order_score(order, weights, success, planned[0].grasps), scores[0],
                        rtol=1e-9)
        first = planned[0].grasps
        planned, expected = planned[1:], [c for c in every if c != first][:k - 1]
    # The alternatives: exactly the enumeration's, ties broken by its stated rule.
    assert [s.grasps for s in planned] == expected
