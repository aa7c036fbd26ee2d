"""Planning queries: the k best grasp sequences for (start, goal, object) under a policy."""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np
from pydantic import BaseModel, Field

from app.model.lab import LabModel, PolicyName
from app.model.planning import PlannedSequence, sample_sequences
from app.services.catalog import Catalog
from app.services.errors import InvalidInput
from app.services.lab_state import LabSnapshot

MAX_K = 50
MAX_SAMPLES = 1000
#: The expert's, the one learned from demonstrations, the one generated from the robot's p.
PolicyChoice = Literal["initial", "learned", "robot"]
POLICIES: tuple[PolicyChoice, ...] = get_args(PolicyChoice)


class PlannedSequencePublic(BaseModel):
    """A sequence in grasp ids with its policy and success probabilities."""

    grasps: list[int]
    policy_probability: float
    success_probability: float


def public_sequence(catalog: Catalog, planned: PlannedSequence) -> PlannedSequencePublic:
    """A planned chain of grasp indices in grasp ids."""
    return PlannedSequencePublic(grasps=catalog.grasp_ids(planned.grasps),
                                 policy_probability=planned.policy_probability,
                                 success_probability=planned.success_probability)


class PlanPublic(BaseModel):
    """The answer to a planning query, best sequence first; empty when none is feasible."""

    start: int
    goal: int
    object: str
    policy: str
    sequences: list[PlannedSequencePublic]
    reason: str | None = Field(default=None, description="why there is no sequence, if none")


def check_policy(policy: str) -> PolicyChoice:
    """The policy name if it is one of POLICIES, else InvalidInput naming the query field."""
    if policy not in POLICIES:
        raise InvalidInput(f"unknown policy {policy!r}; allowed: {', '.join(POLICIES)}",
                           ("query", "policy"))
    return policy  # type: ignore[return-value]


def policy_model(snapshot: LabSnapshot, policy: str) -> tuple[LabModel, PolicyName]:
    """The model and which of its policies a policy name means: `robot` is the initial policy
    of the robot's model (P learned from its executions, paper V)."""
    name = check_policy(policy)
    if name == "robot":
        return snapshot.robot_model(), "initial"
    return snapshot.model, name


def _indices(snapshot: LabSnapshot, object_id: str, start: int, goal: int) -> tuple[int, int, int]:
    """Array indices of a query's object, start and goal (422 naming the bad one)."""
    catalog = snapshot.catalog
    return (catalog.index_of_object(object_id, ("query", "object")),
            catalog.index_of_grasp(start, ("query", "start")),
            catalog.index_of_grasp(goal, ("query", "goal")))


def plan(
    snapshot: LabSnapshot, *, start: int, goal: int, object_id: str, k: int = 3,
    policy: str = "learned",
) -> PlanPublic:
    """The k most probable sequences (exact, II-D) from start to goal within the horizon."""
    name = check_policy(policy)
    model, which = policy_model(snapshot, name)
    if not 1 <= k <= MAX_K:
        raise InvalidInput(f"k must be between 1 and {MAX_K}", ("query", "k"))
    catalog = snapshot.catalog
    m, i, f = _indices(snapshot, object_id, start, goal)
    found = model.plan(which, m, i, f, k)
    return PlanPublic(
        start=start, goal=goal, object=object_id, policy=name,
        sequences=[public_sequence(catalog, s) for s in found],
        reason=None if found else _why_unplannable(snapshot, m, start, goal),
    )


def _why_unplannable(snapshot: LabSnapshot, object_index: int, start: int, goal: int) -> str:
    """A sentence for an empty plan: a grasp ruled out for the object, or no chain within D."""
    item = snapshot.catalog.objects[object_index]
    names = {g.id: g.name for g in snapshot.catalog.grasps}
    for role, grasp in (("start", start), ("goal", goal)):
        if grasp in item.infeasible_grasps:
            return (f"the {role} grasp {grasp} ({names[grasp]}) is impossible for the "
                    f"{item.name.lower()} (seed_data/objects.toml)")
    return (f"no chain of at most {snapshot.model.horizon} transitions with non-zero "
            "probability links them under this policy")


def sample(
    snapshot: LabSnapshot, *, start: int, goal: int, object_id: str, n: int, seed: int,
    policy: str = "learned",
) -> list[list[int]]:
    """n human-like sequences sampled from the stochastic policy (grasp ids), seeded."""
    model, which = policy_model(snapshot, policy)
    if not 1 <= n <= MAX_SAMPLES:
        raise InvalidInput(f"n must be between 1 and {MAX_SAMPLES}", ("query", "n"))
    catalog = snapshot.catalog
    m, i, f = _indices(snapshot, object_id, start, goal)
    sampled = sample_sequences(model.policy_slice(which, m, f).q, i, f, model.horizon, n,
                               np.random.default_rng(seed))
    return [catalog.grasp_ids(chain) for chain in sampled.chains()]
