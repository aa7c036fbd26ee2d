"""Planning for robots: the first k grasp sequences in a plan order, and human-like samples."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query
from starlette.responses import Response

from app.api.answers import AnswerMemoDep
from app.api.schemas import GraspParam, ObjectParam, OrderParam, SamplesPublic
from app.model.planning.table import PlanOrder
from app.services import planning
from app.services.planning import PlanPublic, PolicyChoice

router = APIRouter(tags=["planning"])


@router.get("/plan", response_model=PlanPublic)
async def plan(
    memo: AnswerMemoDep,
    start: GraspParam,
    goal: GraspParam,
    object: ObjectParam,
    k: Annotated[int, Query(ge=1, le=planning.MAX_K)] = 3,
    policy: PolicyChoice = "learned",
    order: OrderParam = "policy",
) -> Response:
    """The first k grasp sequences from start to goal in `order`; [] if none.

    Then `reason` says why.
    """
    return await memo.json(lambda: planning.plan(
        memo.snapshot, start=start, goal=goal, object_id=object, k=k, policy=policy, order=order))


@router.get("/plan/samples", response_model=SamplesPublic)
async def sample_plans(
    memo: AnswerMemoDep,
    start: GraspParam,
    goal: GraspParam,
    object: ObjectParam,
    n: Annotated[int, Query(ge=1, le=planning.MAX_SAMPLES)] = 10,
    seed: Annotated[int, Query(ge=0, le=2**63 - 1)] = 0,
    policy: PolicyChoice = "learned",
    order: Annotated[PlanOrder | None, Query(
        description="sort the samples by this order's score (those reaching the goal first); "
                    "omitted: the order drawn")] = None,
) -> Response:
    """n sequences sampled from the stochastic policy with a seed: human-like variety.

    The same seed gives the same samples at one revision.
    """

    def answer() -> SamplesPublic:
        sequences = planning.sample(memo.snapshot, start=start, goal=goal, object_id=object, n=n,
                                    seed=seed, policy=policy, order=order)
        return SamplesPublic(start=start, goal=goal, object=object, policy=policy, order=order,
                             seed=seed, sequences=sequences)

    return await memo.json(answer)
