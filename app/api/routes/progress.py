"""How learning is going: Fig. 8 histograms, changed plans, subjects, the Fig. 6 graph."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import ReadSessionDep, SnapshotDep, TokenHolder
from app.api.schemas import (
    EntropyReportPublic,
    HistogramPublic,
    PlanChangePublic,
    SubjectCountPublic,
    TransitionGraphPublic,
)
from app.services import progress

router = APIRouter(tags=["progress"])
ObjectParam = Annotated[str, Query(max_length=64, description="object id")]


@router.get("/progress/entropy", response_model=EntropyReportPublic)
def entropy_histograms(
    snapshot: SnapshotDep, object: ObjectParam,
    bins: Annotated[int, Query(ge=1, le=progress.MAX_BINS)] = 10,
) -> EntropyReportPublic:
    """Histograms of H' over parent sets before and after learning, and of their difference
    (the paper's Fig. 8)."""
    report = progress.entropy_report(snapshot, object_id=object, bins=bins)
    h = report.histograms
    return EntropyReportPublic(
        object=report.object, parent_sets=h.parent_sets, changed=h.changed,
        increased=h.increased,
        initial=HistogramPublic(edges=h.edges.tolist(), counts=h.initial.tolist()),
        learned=HistogramPublic(edges=h.edges.tolist(), counts=h.learned.tolist()),
        difference=HistogramPublic(edges=h.difference_edges.tolist(),
                                   counts=h.difference.tolist()))


@router.get("/progress/changed-plans", response_model=list[PlanChangePublic])
def changed_plans(
    snapshot: SnapshotDep, object: ObjectParam,
    limit: Annotated[int, Query(ge=1, le=10000)] = 50,
) -> list[PlanChangePublic]:
    """(start, goal) pairs whose best sequence changed through learning (Fig. 9), largest
    change of probability first."""
    return [PlanChangePublic.model_validate(c, from_attributes=True)
            for c in progress.plan_changes(snapshot, object_id=object, limit=limit)]


@router.get("/progress/subjects", response_model=list[SubjectCountPublic])
def subjects(
    session: ReadSessionDep, _reader: TokenHolder,
    object: Annotated[str | None, Query(max_length=64)] = None,
) -> list[SubjectCountPublic]:
    """Demonstrations per subject (standing and retracted), most first."""
    return [SubjectCountPublic.model_validate(c, from_attributes=True)
            for c in progress.subject_counts(session, object_id=object)]


@router.get("/graph", response_model=TransitionGraphPublic)
def transition_graph(
    snapshot: SnapshotDep,
    object: Annotated[str | None, Query(max_length=64, description="omit for Fig. 6")] = None,
) -> TransitionGraphPublic:
    """The Grasp Transition Graph with its groups and a layout (Fig. 6; per object if given)."""
    return TransitionGraphPublic.model_validate(
        progress.transition_graph(snapshot, object_id=object), from_attributes=True)
