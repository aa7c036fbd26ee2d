"""Active learning: which demonstrations to record next, and how entropy changed."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import SnapshotDep
from app.api.schemas import ParentSetEntropyPublic, PolicyParam, QueryPublic
from app.services import queries

router = APIRouter(tags=["active learning"])


@router.get("/queries", response_model=list[QueryPublic])
def ranked_queries(
    snapshot: SnapshotDep,
    object: Annotated[str | None, Query(max_length=64)] = None,
    limit: Annotated[int, Query(ge=1, le=queries.MAX_LIMIT)] = 20,
    policy: PolicyParam = "learned",
) -> list[QueryPublic]:
    """Parent sets (start, goal, object) by normalised entropy, best query first (eq. 19)."""
    return [QueryPublic.model_validate(q, from_attributes=True)
            for q in queries.ranked(snapshot, object_id=object, limit=limit, policy=policy)]


@router.get("/queries/next", response_model=QueryPublic)
def next_query(
    snapshot: SnapshotDep, object: Annotated[str | None, Query(max_length=64)] = None,
    policy: PolicyParam = "learned",
) -> QueryPublic:
    """The single most useful demonstration to record next."""
    return QueryPublic.model_validate(
        queries.next_query(snapshot, object_id=object, policy=policy), from_attributes=True)


@router.get("/entropy", response_model=list[ParentSetEntropyPublic])
def entropy(
    snapshot: SnapshotDep, object: Annotated[str | None, Query(max_length=64)] = None,
) -> list[ParentSetEntropyPublic]:
    """H' per parent set under the initial and the learned policy (paper Fig. 8)."""
    return [ParentSetEntropyPublic.model_validate(e, from_attributes=True)
            for e in queries.entropy_changes(snapshot, object_id=object)]
