"""Active learning: which demonstrations to record next, and how entropy changed."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query
from starlette.responses import Response

from app.api.answers import AnswerMemoDep
from app.api.contract import error_responses
from app.api.deps import SnapshotDep
from app.api.schemas import ObjectFilter
from app.model.active.strategies import QueryStrategy
from app.services.active import queries
from app.services.active.queries import ParentSetEntropyPublic, QueryPublic
from app.services.planning import PolicyChoice

router = APIRouter(tags=["active learning"])

StrategyFilter = Annotated[QueryStrategy | None, Query(
    description="ranking strategy; default: the lab's query_strategy setting")]


@router.get("/queries", response_model=list[QueryPublic])
def list_queries(
    snapshot: SnapshotDep,
    object: ObjectFilter = None,
    limit: Annotated[int, Query(ge=1, le=queries.MAX_LIMIT)] = 20,
    policy: PolicyChoice = "learned",
    strategy: StrategyFilter = None,
) -> list[QueryPublic]:
    """Parent sets (start, goal, object) ranked by the query strategy, best query first.

    The strategy defaults to the lab's query_strategy setting.
    """
    return queries.ranked(snapshot, object_id=object, limit=limit, policy=policy,
                          strategy=strategy)


@router.get("/queries/next", response_model=QueryPublic, responses=error_responses(404))
async def next_query(
    memo: AnswerMemoDep, object: ObjectFilter = None, policy: PolicyChoice = "learned",
    strategy: StrategyFilter = None,
) -> Response:
    """The single most useful demonstration to record next, by the query strategy."""
    return await memo.json(lambda: queries.next_query(
        memo.snapshot, object_id=object, policy=policy, strategy=strategy))


@router.get("/entropy", response_model=list[ParentSetEntropyPublic])
def entropy_changes(
    snapshot: SnapshotDep, object: ObjectFilter = None,
) -> list[ParentSetEntropyPublic]:
    """H' per parent set under the initial and the learned policy (paper Fig. 8)."""
    return queries.entropy_changes(snapshot, object_id=object)
