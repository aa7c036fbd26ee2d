"""Active learning: which demonstrations to record next, and how entropy changed."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request
from starlette.responses import Response

from app.api.answers import memoised_json
from app.api.contract import error_responses
from app.api.deps import CacheDep, SnapshotDep
from app.api.schemas import ObjectFilter
from app.services import queries
from app.services.planning import PolicyChoice
from app.services.queries import ParentSetEntropyPublic, QueryPublic

router = APIRouter(tags=["active learning"])


@router.get("/queries", response_model=list[QueryPublic])
def ranked_queries(
    snapshot: SnapshotDep,
    object: ObjectFilter = None,
    limit: Annotated[int, Query(ge=1, le=queries.MAX_LIMIT)] = 20,
    policy: PolicyChoice = "learned",
) -> list[QueryPublic]:
    """Parent sets (start, goal, object) by normalised entropy, best query first (eq. 19)."""
    return queries.ranked(snapshot, object_id=object, limit=limit, policy=policy)


@router.get("/queries/next", response_model=QueryPublic, responses=error_responses(404))
async def next_query(
    snapshot: SnapshotDep, cache: CacheDep, request: Request, object: ObjectFilter = None,
    policy: PolicyChoice = "learned",
) -> Response:
    """The single most useful demonstration to record next."""
    return await memoised_json(
        cache, snapshot, request,
        lambda: queries.next_query(snapshot, object_id=object, policy=policy))


@router.get("/entropy", response_model=list[ParentSetEntropyPublic])
def entropy(
    snapshot: SnapshotDep, object: ObjectFilter = None,
) -> list[ParentSetEntropyPublic]:
    """H' per parent set under the initial and the learned policy (paper Fig. 8)."""
    return queries.entropy_changes(snapshot, object_id=object)
