"""Plans on the seed lab (seed_data/) in every order, against the enumeration of all chains."""

from __future__ import annotations

import numpy as np
import pytest

from app.model.planning.table import PLAN_ORDERS
from app.services.experiments import SeedLab
from tests.model.plans import assert_plans_match_enumeration


@pytest.fixture(scope="module")
def seed_lab() -> SeedLab:
    return SeedLab.load()


def _some_triples(model, count: int, rng: np.random.Generator) -> list[tuple[int, int, int]]:
    """`count` (object, start, goal) triples of decided parent sets, spread over the objects."""
    decided = np.argwhere(model.prior.decided)
    return [tuple(int(v) for v in decided[i]) for i in rng.choice(len(decided), count,
                                                                   replace=False)]


@pytest.mark.slow
@pytest.mark.parametrize("order", PLAN_ORDERS)
def test_seed_plans_equal_enumeration(seed_lab, order) -> None:
    seed, model = seed_lab.seed, seed_lab.model
    ids = [o.id for o in seed.objects]
    review = [(ids.index("pen"), 23, 19), (ids.index("ball"), 10, 23)]  # 24 -> 20, 11 -> 24
    for m, start, goal in review + _some_triples(model, 5, np.random.default_rng(8)):
        weights = model.prior.q[m, :, goal, :]
        planned = model.plan("initial", m, start, goal, 3, order)
        assert_plans_match_enumeration(planned, weights, model.success[m], start, goal,
                                       model.horizon, 3, order)
