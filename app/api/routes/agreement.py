"""Where subjects disagree: per parent set, the divergence of their posteriors."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import ReadSessionDep, SnapshotDep
from app.api.schemas import ObjectParam
from app.services.active import agreement
from app.services.active.agreement import AgreementPublic

router = APIRouter(tags=["progress"])


@router.get("/agreement", response_model=AgreementPublic)
def subject_agreement(
    session: ReadSessionDep,
    snapshot: SnapshotDep,
    object: ObjectParam,
    limit: Annotated[int, Query(ge=1, le=agreement.MAX_LIMIT)] = agreement.MAX_LIMIT,
) -> AgreementPublic:
    """Per parent set demonstrated by two or more subjects.

    The Jensen-Shannon divergence of their posteriors, most disputed first (a matter of habit
    rather than of the object).
    """
    return agreement.agreement(session, snapshot, object_id=object, limit=limit)
