"""The drawing of the Grasp Transition Graph: hubs inside, groups on arcs of a ring."""

from __future__ import annotations

import math

from app.model.graph import GraspGroups
from app.model.graph_layout import CENTRE, HUB_RADIUS, RING_RADIUS, group_layout


def _radius(point: tuple[float, float]) -> float:
    return math.dist(point, CENTRE)


def test_hubs_inside_groups_on_the_ring_in_the_unit_square() -> None:
    groups = GraspGroups(hubs=(6, 7, 8), groups=((1, 2, 3, 4), (16, 20), (18,)))
    positions = group_layout(groups)
    assert sorted(positions) == [1, 2, 3, 4, 6, 7, 8, 16, 18, 20]
    assert all(math.isclose(_radius(positions[h]), HUB_RADIUS) for h in (6, 7, 8))
    assert all(math.isclose(_radius(positions[g]), RING_RADIUS) for g in (1, 2, 3, 4, 16, 18, 20))
    assert all(0 <= x <= 1 and 0 <= y <= 1 for x, y in positions.values())
    # The largest group is centred at the top (small y in SVG coordinates).
    assert max(positions[g][1] for g in (1, 2, 3, 4)) < CENTRE[1]


def test_group_members_are_neighbours_on_the_ring() -> None:
    positions = group_layout(GraspGroups(hubs=(), groups=((1, 2), (3, 4))))
    within = math.dist(positions[1], positions[2])
    between = min(math.dist(positions[a], positions[b]) for a in (1, 2) for b in (3, 4))
    assert within < between


def test_a_single_hub_sits_in_the_centre() -> None:
    assert group_layout(GraspGroups(hubs=(5,), groups=())) == {5: CENTRE}
