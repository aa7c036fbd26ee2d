"""How learning is going: when to stop, Fig. 8 histograms, changed plans, subjects."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import KnownObjectFilter, ReadSessionDep, SettingsDep, SnapshotDep, TokenHolder
from app.api.schemas import ObjectFilter, ObjectParam
from app.model.active.stopping import DEFAULT_MOST_CHANGED, DEFAULT_STOP_WINDOW
from app.model.active.strategies import PAPER_BATCH
from app.services.active import progress
from app.services.active.progress import (
    EntropyReportPublic,
    ObjectProgressPublic,
    PlanChangePublic,
    SubjectCountPublic,
)

router = APIRouter(prefix="/progress", tags=["progress"])


@router.get("", response_model=list[ObjectProgressPublic])
def object_progress(
    session: ReadSessionDep,
    snapshot: SnapshotDep,
    settings: SettingsDep,
    object: ObjectFilter = None,
    batch: Annotated[int, Query(ge=1, le=progress.MAX_BATCH)] = PAPER_BATCH,
    threshold: Annotated[float | None, Query(
        ge=0, allow_inf_nan=False,
        description="the earlier rule: plan_changes_below_threshold when the best next "
        "recording is expected to change fewer plans; default: the stop_threshold setting",
    )] = None,
    window: Annotated[int, Query(
        ge=1, le=progress.MAX_WINDOW,
        description="recordings of an object over which the stopping rule compares its plans",
    )] = DEFAULT_STOP_WINDOW,
    most_changed: Annotated[float, Query(
        ge=0, le=1, allow_inf_nan=False,
        description="stop once fewer than this fraction of an object's plans changed over the "
        "window",
    )] = DEFAULT_MOST_CHANGED,
) -> list[ObjectProgressPublic]:
    """Per object: demonstrations so far, the best next queries, changed plans and a stop advice.

    The lab strategy's best next query and next batch (the Record queue's) with the plans they are
    expected to change, the plans the last `window` recordings changed and a recommended stop, and a
    summary of the subjects' agreement.
    """
    return progress.progress(session, snapshot, object_id=object, batch=batch,
                             threshold=threshold, default_threshold=settings.stop_threshold,
                             window=window, most_changed=most_changed)


@router.get("/entropy", response_model=EntropyReportPublic)
def entropy_histograms(
    snapshot: SnapshotDep, object: ObjectParam,
    bins: Annotated[int, Query(ge=1, le=progress.MAX_BINS)] = 10,
) -> EntropyReportPublic:
    """Histograms of H' over parent sets before and after learning, and of their difference.

    The paper's Fig. 8.
    """
    return progress.entropy_report(snapshot, object_id=object, bins=bins)


@router.get("/changed-plans", response_model=list[PlanChangePublic])
def changed_plans(
    snapshot: SnapshotDep, object: ObjectParam,
    limit: Annotated[int, Query(ge=1, le=progress.MAX_PLAN_CHANGES)] = 50,
) -> list[PlanChangePublic]:
    """(start, goal) pairs whose best sequence changed through learning (Fig. 9).

    Largest change of probability first.
    """
    return progress.plan_changes(snapshot, object_id=object, limit=limit)


@router.get("/subjects", response_model=list[SubjectCountPublic])
def subject_counts(
    session: ReadSessionDep, _reader: TokenHolder, object: KnownObjectFilter,
) -> list[SubjectCountPublic]:
    """Demonstrations per subject (standing and retracted), most first."""
    return progress.subject_counts(session, object_id=object)
