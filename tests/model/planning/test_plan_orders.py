"""The comparison of plan orders against the enumeration of every chain."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from app.model import baseline
from app.model.lab import build_lab_model
from app.model.planning.orders import compare_plan_orders, first_plans
from app.model.planning.table import PLAN_ORDERS
from tests.model.plans import order_score

_P = arrays(np.float64, (5, 5), elements=st.sampled_from([0.0, 0.2, 0.8, 1.0]))
_FEASIBLE = arrays(np.bool_, (2, 5), elements=st.booleans() | st.just(True))


@settings(max_examples=40, deadline=None)
@given(_P, _FEASIBLE)
def test_comparison_equals_the_enumerated_first_chains(p, feasible) -> None:
    """Each order's first chain is the enumeration's (for success and likelihood, one of the
    chains tied with its best, as the plan table keeps it), and the comparison's numbers are
    those of these chains."""
    model = build_lab_model(transition_p=p, feasible=feasible, horizon=3, prior_strength=30.0)
    q = model.prior.q
    first = {order: [] for order in PLAN_ORDERS}
    surest = []
    tables = {(order, m): first_plans(model, "initial", order, m)[0]
              for order in PLAN_ORDERS for m in range(model.n_objects)}
    for m, start, goal in np.argwhere(model.prior.decided):
        weights, success = q[m, :, goal, :], model.success[m]
        for order in PLAN_ORDERS:
            every = baseline.ordered_chains(weights, success, start, goal, 3, order)
            chain = tuple(int(g) for g in tables[order, m][goal, start] if g >= 0)
            if order == "policy":
                assert chain == every[0]
            else:
                assert_allclose(order_score(order, weights, success, chain),
                                order_score(order, weights, success, every[0]), rtol=1e-9)
            first[order].append(chain)
        surest.append(baseline.chain_product(success, first["success"][-1]))
    comparisons = {c.order: c for c in compare_plan_orders(model, "initial")}
    for order in PLAN_ORDERS:
        c = comparisons[order]
        assert c.triples == len(surest)
        if not surest:
            continue
        m_s_g = np.argwhere(model.prior.decided)
        ratios = [baseline.chain_product(model.success[m], chain) / best
                  for (m, _, _), chain, best in zip(m_s_g, first[order], surest)]
        assert_allclose(c.median_ratio, np.median(ratios))
        assert_allclose(c.worst_ratio, min(ratios))
        assert c.surest == np.mean(np.isclose(ratios, 1.0, rtol=1e-9))
        assert_allclose(c.mean_transitions, np.mean([len(chain) - 1 for chain in first[order]]))
    assert comparisons["success"].surest == 1.0 and comparisons["policy"].same_as_policy == 1.0
