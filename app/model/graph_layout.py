"""A drawing of the Grasp Transition Graph (Fig. 6) that shows its groups at a glance.

The hubs (groupA) sit on an inner circle; every other group takes an arc of an outer ring,
its length in proportion to the group's size, with a gap between groups, so that the edges
of B, C and D run through A, as the paper describes. Coordinates are in the unit square,
deterministic, and shared by the page's SVG and the CLI's PNG.
"""

from __future__ import annotations

import math

from app.model.graph import GraspGroups

CENTRE = (0.5, 0.5)
HUB_RADIUS = 0.17
RING_RADIUS = 0.42
GROUP_GAP = 0.35  # radians between neighbouring groups on the ring


def _on_circle(radius: float, angle: float) -> tuple[float, float]:
    """The point at `angle` (radians, 0 = up, clockwise) on a circle about CENTRE."""
    return (CENTRE[0] + radius * math.sin(angle), CENTRE[1] - radius * math.cos(angle))


def group_layout(groups: GraspGroups) -> dict[int, tuple[float, float]]:
    """Each grasp's position (x, y) in [0, 1]^2 from hubs and groups, y pointing down as in SVG."""
    positions: dict[int, tuple[float, float]] = {}
    hubs = groups.hubs
    for k, grasp in enumerate(hubs):
        radius = HUB_RADIUS if len(hubs) > 1 else 0.0
        positions[grasp] = _on_circle(radius, 2 * math.pi * k / max(len(hubs), 1))
    members = sum(len(group) for group in groups.groups)
    if not members:
        return positions
    gaps = GROUP_GAP * len(groups.groups) if len(groups.groups) > 1 else 0.0
    per_member = (2 * math.pi - gaps) / members
    angle = -per_member * len(groups.groups[0]) / 2  # centre the largest group at the top
    for group in groups.groups:
        for k, grasp in enumerate(group):
            positions[grasp] = _on_circle(RING_RADIUS, angle + per_member * (k + 0.5))
        angle += per_member * len(group) + (GROUP_GAP if gaps else 0.0)
    return positions
