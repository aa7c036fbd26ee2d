"""Advice per object: when to stop recording, where subjects disagree, what the robot learned."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import ReadSessionDep, SettingsDep, SnapshotDep
from app.api.schemas import AgreementPublic, ObjectProgressPublic, TransitionEstimatePublic
from app.model.strategies import PAPER_BATCH
from app.services import advice, robot

router = APIRouter(tags=["progress"])


@router.get("/progress", response_model=list[ObjectProgressPublic])
def progress(
    session: ReadSessionDep,
    snapshot: SnapshotDep,
    settings: SettingsDep,
    object: Annotated[str | None, Query(max_length=64, description="omit for every object")]
    = None,
    batch: Annotated[int, Query(ge=1, le=advice.MAX_BATCH)] = PAPER_BATCH,
    threshold: Annotated[float | None, Query(
        ge=0, allow_inf_nan=False,
        description="stop below this expected gain (nats); default: the stop_threshold setting",
    )] = None,
) -> list[ObjectProgressPublic]:
    """Per object: demonstrations so far, the expected information gain of the best next query
    and of the next batch with a recommended stop, and a summary of the subjects' agreement."""
    found = advice.progress(session, snapshot, object_id=object, batch=batch,
                            threshold=threshold, default_threshold=settings.stop_threshold)
    return [ObjectProgressPublic.model_validate(p, from_attributes=True) for p in found]


@router.get("/agreement", response_model=AgreementPublic)
def agreement(
    session: ReadSessionDep,
    snapshot: SnapshotDep,
    object: Annotated[str, Query(max_length=64)],
    limit: Annotated[int, Query(ge=1, le=advice.MAX_LIMIT)] = advice.MAX_LIMIT,
) -> AgreementPublic:
    """Per parent set demonstrated by two or more subjects: the Jensen-Shannon divergence of
    their posteriors, most disputed first (a matter of habit rather than of the object)."""
    return AgreementPublic.model_validate(
        advice.agreement(session, snapshot, object_id=object, limit=limit), from_attributes=True)


@router.get("/robot/estimates", response_model=list[TransitionEstimatePublic])
def robot_estimates(
    snapshot: SnapshotDep, object: Annotated[str | None, Query(max_length=64)] = None,
) -> list[TransitionEstimatePublic]:
    """Per transition the robot has tried: successes, failures, the expert's p and the Beta
    posterior of p_ijm that `policy=robot` plans with."""
    return [TransitionEstimatePublic.model_validate(e, from_attributes=True)
            for e in robot.estimates(snapshot, object_id=object)]
