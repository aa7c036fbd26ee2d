"""Planning for robots: the k best grasp sequences, and samples of human-like ones."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import SnapshotDep
from app.api.schemas import ObjectParam, SamplesPublic
from app.services import planning
from app.services.planning import PlanPublic, PolicyChoice

router = APIRouter(tags=["planning"])


@router.get("/plan", response_model=PlanPublic)
def plan(
    snapshot: SnapshotDep,
    start: Annotated[int, Query(description="start grasp number")],
    goal: Annotated[int, Query(description="goal grasp number")],
    object: ObjectParam,
    k: Annotated[int, Query(ge=1, le=planning.MAX_K)] = 3,
    policy: PolicyChoice = "learned",
) -> PlanPublic:
    """The k most probable grasp sequences from start to goal (best first); [] if none."""
    return planning.plan(snapshot, start=start, goal=goal, object_id=object, k=k, policy=policy)


@router.get("/plan/samples", response_model=SamplesPublic)
def samples(
    snapshot: SnapshotDep,
    start: int,
    goal: int,
    object: ObjectParam,
    n: Annotated[int, Query(ge=1, le=planning.MAX_SAMPLES)] = 10,
    seed: Annotated[int, Query(ge=0, le=2**63 - 1)] = 0,
    policy: PolicyChoice = "learned",
) -> SamplesPublic:
    """n sequences sampled from the stochastic policy with a seed (human-like variety)."""
    sequences = planning.sample(snapshot, start=start, goal=goal, object_id=object, n=n,
                                seed=seed, policy=policy)
    return SamplesPublic(start=start, goal=goal, object=object, policy=policy, seed=seed,
                         sequences=sequences)
