"""Planning queries: the first k grasp sequences for (start, goal, object) in a plan order.

The sequences are those of one policy (learned, initial, robot or inferred).
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np
from pydantic import BaseModel, Field

from app.errors import InvalidInput
from app.model.lab import LabModel, PolicyName
from app.model.planning.orders import OrderComparison, compare_plan_orders
from app.model.planning.sampling import ranked_samples, sample_sequences
from app.model.planning.table import PLAN_ORDERS, PlannedSequence, PlanOrder
from app.services.lab.catalog import Catalog
from app.services.lab.state import LabSnapshot

MAX_K = 50
MAX_SAMPLES = 1000
#: The expert's, the one learned from demonstrations, the one generated from the robot's p, and
#: the one generated from the p inferred from the demonstrations (paper V).
PolicyChoice = Literal["initial", "learned", "robot", "inferred"]
POLICIES: tuple[PolicyChoice, ...] = get_args(PolicyChoice)
#: What each plan order puts first (II-D), for the API's and the CLI's help.
ORDER_HELP = ("policy (default): the policy's generation first (II-D), then the sequences that "
              "stray least from its choices; success: by success probability (product of p); "
              "likelihood: by policy probability (product of q)")


class PlannedSequencePublic(BaseModel):
    """A sequence in grasp ids, the part each holds, and its probabilities and choice score."""

    grasps: list[int]
    parts: list[str | None] = Field(
        description="the part of the object each grasp holds (seed_data/objects.toml; null for a "
                    "grasp the object rules out): each step stays on a part or slides to an "
                    "adjacent one")
    policy_probability: float = Field(
        description="product of q along the sequence: how probable a human performs it")
    success_probability: float = Field(
        description="product of p along the sequence (eq. 13): the chance the hand succeeds")
    choice_score: float = Field(
        description="product over its steps of q(step) / max q at that step: 1 when every step "
                    "is the policy's most probable action")


def public_sequence(
    catalog: Catalog, planned: PlannedSequence, object_index: int
) -> PlannedSequencePublic:
    """A planned chain of grasp indices as grasp ids, with the parts held and its three numbers.

    The part of the object each grasp holds.
    """
    grasps = catalog.grasp_ids(planned.grasps)
    item = catalog.objects[object_index]
    parts = [None if (part := item.part_of(g)) is None else part.name for g in grasps]
    return PlannedSequencePublic(grasps=grasps, parts=parts,
                                 policy_probability=planned.policy_probability,
                                 success_probability=planned.success_probability,
                                 choice_score=planned.choice_score)


class PlanPublic(BaseModel):
    """The answer to a planning query, first sequence first; empty when none is feasible."""

    start: int
    goal: int
    object: str
    policy: str
    order: PlanOrder = Field(
        description="policy: the policy's own generation first, then the sequences of highest "
                    "choice score; success: by success probability; likelihood: by policy "
                    "probability")
    sequences: list[PlannedSequencePublic]
    reason: str | None = Field(default=None, description="why there is no sequence, if none")


def check_policy(policy: str) -> PolicyChoice:
    """The policy name if it is one of POLICIES, else InvalidInput naming the query field."""
    if policy not in POLICIES:
        raise InvalidInput(f"unknown policy {policy!r}; allowed: {', '.join(POLICIES)}",
                           ("query", "policy"))
    return policy  # type: ignore[return-value]


def check_order(order: str) -> PlanOrder:
    """The plan order if it is one of PLAN_ORDERS, else InvalidInput naming the query field."""
    if order not in PLAN_ORDERS:
        raise InvalidInput(f"unknown order {order!r}; allowed: {', '.join(PLAN_ORDERS)}",
                           ("query", "order"))
    return order  # type: ignore[return-value]


def policy_model(snapshot: LabSnapshot, policy: str) -> tuple[LabModel, PolicyName]:
    """The model and which of its policies a policy name means.

    `robot` is the initial policy of the robot's model (P learned from its executions, paper V),
    `inferred` that of the model whose P is inferred from the demonstrations (q ~ Q*(p),
    `model.inference`).
    """
    name = check_policy(policy)
    if name == "robot":
        return snapshot.robot_model(), "initial"
    if name == "inferred":
        return snapshot.inferred_model(), "initial"
    return snapshot.model, name


def _indices(snapshot: LabSnapshot, object_id: str, start: int, goal: int) -> tuple[int, int, int]:
    """Array indices of a query's object, start and goal (422 naming the bad one)."""
    catalog = snapshot.catalog
    return (catalog.index_of_object(object_id, ("query", "object")),
            catalog.index_of_grasp(start, ("query", "start")),
            catalog.index_of_grasp(goal, ("query", "goal")))


def plan(
    snapshot: LabSnapshot, *, start: int, goal: int, object_id: str, k: int = 3,
    policy: str = "learned", order: str = "policy",
) -> PlanPublic:
    """The first k sequences from start to goal within the horizon in `order` (II-D).

    The policy's own generation then the alternatives closest to its choices, or the k best by
    success or by policy probability (exact).
    """
    name = check_policy(policy)
    chosen_order = check_order(order)
    model, which = policy_model(snapshot, name)
    if not 1 <= k <= MAX_K:
        raise InvalidInput(f"k must be between 1 and {MAX_K}", ("query", "k"))
    catalog = snapshot.catalog
    m, i, f = _indices(snapshot, object_id, start, goal)
    found = model.plan(which, m, i, f, k, chosen_order)
    return PlanPublic(
        start=start, goal=goal, object=object_id, policy=name, order=chosen_order,
        sequences=[public_sequence(catalog, s, m) for s in found],
        reason=None if found else _why_unplannable(snapshot, m, start, goal),
    )


def _why_unplannable(snapshot: LabSnapshot, object_index: int, start: int, goal: int) -> str:
    """A sentence for an empty plan: a grasp ruled out for the object, or no chain within D.

    Saying so when start and goal hold different parts of the object.
    """
    item = snapshot.catalog.objects[object_index]
    names = {g.id: g.name for g in snapshot.catalog.grasps}
    for role, grasp in (("start", start), ("goal", goal)):
        if grasp in item.infeasible_grasps:
            return (f"the {role} grasp {grasp} ({names[grasp]}) is impossible for the "
                    f"{item.name.lower()} (seed_data/objects.toml)")
    reason = (f"no chain of at most {snapshot.model.horizon} transitions with non-zero "
              "probability links them under this policy")
    parts = [item.part_of(grasp) for grasp in (start, goal)]
    if parts[0] is not None and parts[1] is not None and parts[0] != parts[1]:
        reason += (f"; the start grasp holds the {item.name.lower()}'s {parts[0].name}, the goal "
                   f"grasp its {parts[1].name}")
        if parts[1].name not in parts[0].adjacent:
            reason += (", and the hand cannot slide between them without letting go of the "
                       "object (seed_data/objects.toml)")
    return reason


def sample(
    snapshot: LabSnapshot, *, start: int, goal: int, object_id: str, n: int, seed: int,
    policy: str = "learned", order: str | None = None,
) -> list[list[int]]:
    """n human-like sequences sampled from the stochastic policy (grasp ids), seeded.

    In the order drawn, or sorted by an order's score (those that reach the goal first; equal
    scores keep the order drawn).
    """
    model, which = policy_model(snapshot, policy)
    chosen_order = None if order is None else check_order(order)
    if not 1 <= n <= MAX_SAMPLES:
        raise InvalidInput(f"n must be between 1 and {MAX_SAMPLES}", ("query", "n"))
    catalog = snapshot.catalog
    m, i, f = _indices(snapshot, object_id, start, goal)
    weights = model.policy_slice(which, m, f).q
    sampled = sample_sequences(weights, i, f, model.horizon, n, np.random.default_rng(seed))
    chains = sampled.chains()
    if chosen_order is not None:
        chains = ranked_samples(sampled, weights, model.success[m], chosen_order)
    return [catalog.grasp_ids(chain) for chain in chains]


def compare_orders(snapshot: LabSnapshot, *, policy: str = "initial") -> list[OrderComparison]:
    """How often each order's first sequence is the surest within D (II-D).

    Over every (object, start, goal) of the lab with a plan under the policy.
    """
    model, which = policy_model(snapshot, policy)
    return compare_plan_orders(model, which)
