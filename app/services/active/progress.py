"""How the lab's learning is going, per object.

Recordings so far, when to stop (whether the plans still change, with the lab strategy's next
queries, `app.model.active.stopping`), the Fig. 8 histograms, the plans learning changed (Fig. 9)
and the demonstrations per subject, in ids for the API.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, Field
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.tables import DemonstrationRow
from app.errors import InvalidInput, ServiceError
from app.model.active.entropy import entropies
from app.model.active.progress import changed_best_plans, entropy_histograms, ranked_by_shift
from app.model.active.stopping import (
    DEFAULT_MOST_CHANGED,
    DEFAULT_STOP_THRESHOLD,
    DEFAULT_STOP_WINDOW,
    stopping_advice,
)
from app.model.active.strategies import PAPER_BATCH
from app.model.lab import LabModel
from app.model.learning import observations
from app.services.active.agreement import (
    AgreementSummaryPublic,
    agreement_summary,
    compared_parent_sets,
    object_agreement,
)
from app.services.lab.state import LabSnapshot
from app.services.planning import PlannedSequencePublic, public_sequence
from app.services.recording.demonstrations import parse_sequence

MAX_BATCH = 1000
MAX_WINDOW = 100_000
MAX_BINS = 100
MAX_PLAN_CHANGES = 10000


class QueryKeyPublic(BaseModel):
    """A query (parent set) of an object, in grasp ids."""

    start: int
    goal: int


class StoppingPublic(BaseModel):
    """The best next query and batch, the plans they may change, and whether to stop.

    The lab strategy's best next query and next batch (what the Record queue gives), the plans they
    are expected to change, the plans the last `window` recordings changed, and whether to stop
    (`app.model.active.stopping`).
    """

    strategy: str = Field(description="the lab's query_strategy, which chose the queries")
    best_query: QueryKeyPublic | None
    best_plan_changes: float = Field(
        description="expected number of generated plans whose choice one recording of the best "
        "next query flips")
    batch: list[QueryKeyPublic]
    batch_size: int
    batch_plan_changes: float = Field(description="the same, summed over the next batch")
    most_plan_changes: float = Field(description="the most plan changes any one query offers")
    threshold: float = Field(description="the earlier rule's limit of most_plan_changes")
    plan_changes_below_threshold: bool = Field(
        description="most_plan_changes < threshold: the earlier rule, which stopped early")
    plan_agreement: float = Field(
        description="expected plan agreement: the posterior probability that a generated plan "
        "is the one the humans would most likely take at every step, over the decided pairs")
    window: int = Field(description="recordings of the object over which plans are compared")
    changed_plans: int | None = Field(
        description="generated plans that changed over the object's last `window` "
        "demonstrations (null: fewer recordings so far)")
    plans: int = Field(description="decided (start, goal) pairs of the object: its plans")
    most_changed: float = Field(description="stop once changed_plans < most_changed * plans")
    stop: bool = Field(description="changed_plans < most_changed * plans (the plans have "
                       "settled), or nothing left to ask")


class ObjectProgressPublic(BaseModel):
    """One object's recording so far, when to stop, and how much its subjects agree."""

    object: str
    demonstrations: int = Field(description="standing (not retracted) demonstrations")
    subjects: int
    stopping: StoppingPublic
    agreement: AgreementSummaryPublic


class HistogramPublic(BaseModel):
    """Counts of parent sets per bin; edges has one more entry than counts."""

    edges: list[float]
    counts: list[int]


class EntropyReportPublic(BaseModel):
    """Fig. 8 for one object: histograms of H' before/after learning and of their difference."""

    object: str
    parent_sets: int
    changed: int
    increased: int = Field(description="parent sets whose H' rose through learning")
    initial: HistogramPublic
    learned: HistogramPublic
    difference: HistogramPublic = Field(
        description="Delta = H'_initial - H'_learned over the changed parent sets")


class PlanChangePublic(BaseModel):
    """A (start, goal) whose best sequence changed through learning (grasp ids)."""

    start: int
    goal: int
    initial: PlannedSequencePublic | None
    learned: PlannedSequencePublic | None


class SubjectCountPublic(BaseModel):
    """How many standing (not retracted) and retracted demonstrations a subject gave."""

    subject: str
    demonstrations: int
    retracted: int


def _earlier_model(
    session: Session, snapshot: LabSnapshot, object_index: int, window: int
) -> LabModel | None:
    """The model without the object's last `window` standing demonstrations; None if it has fewer.

    Eq. 17 is a function of the counts: this is the model as it was then.
    """
    catalog = snapshot.catalog
    rows = session.scalars(
        select(DemonstrationRow.sequence)
        .where(DemonstrationRow.object_id == catalog.objects[object_index].id,
               DemonstrationRow.retracted_at.is_(None))
        .order_by(DemonstrationRow.id.desc()).limit(window)).all()
    if len(rows) < window:
        return None
    horizon = snapshot.model.horizon
    try:
        observed = [o for sequence in rows for o in observations(
            [catalog.index_of_grasp(g, ()) for g in parse_sequence(sequence)], horizon)]
        return snapshot.model.with_observations(object_index, observed, delta=-1)
    except (ValueError, ServiceError):  # recorded under another horizon or catalog
        return None


def _stopping(
    session: Session, snapshot: LabSnapshot, object_index: int, batch: int, threshold: float,
    window: int, most_changed: float,
) -> StoppingPublic:
    advice = stopping_advice(snapshot.model, object_index, batch=batch, threshold=threshold,
                             strategy_name=snapshot.hyperparameters.query_strategy,
                             earlier=_earlier_model(session, snapshot, object_index, window),
                             window=window, most_changed=most_changed)
    grasps = snapshot.catalog.grasps
    queries = [QueryKeyPublic(start=grasps[i].id, goal=grasps[f].id) for i, f in advice.batch]
    return StoppingPublic(
        strategy=advice.strategy, best_query=queries[0] if queries else None,
        best_plan_changes=advice.best_plan_changes, batch=queries, batch_size=batch,
        batch_plan_changes=advice.batch_plan_changes,
        most_plan_changes=advice.most_plan_changes, threshold=advice.threshold,
        plan_changes_below_threshold=advice.most_plan_changes < advice.threshold,
        plan_agreement=advice.plan_agreement, window=advice.window,
        changed_plans=advice.changed, plans=advice.pairs, most_changed=advice.most_changed,
        stop=advice.stop)


def progress(
    session: Session,
    snapshot: LabSnapshot,
    *,
    object_id: str | None = None,
    batch: int = PAPER_BATCH,
    threshold: float | None = None,
    default_threshold: float = DEFAULT_STOP_THRESHOLD,
    window: int = DEFAULT_STOP_WINDOW,
    most_changed: float = DEFAULT_MOST_CHANGED,
) -> list[ObjectProgressPublic]:
    """Per object (or the one given), in catalog order.

    Demonstrations so far, stopping advice (stop once fewer than `most_changed` of the plans
    changed over the last `window` recordings; the earlier measure against `threshold`, default
    the lab's `default_threshold`) and the subjects' agreement.
    """
    threshold = default_threshold if threshold is None else threshold
    if not 1 <= batch <= MAX_BATCH:
        raise InvalidInput(f"batch must be between 1 and {MAX_BATCH}", ("query", "batch"))
    if not (math.isfinite(threshold) and threshold >= 0):
        raise InvalidInput("threshold must be a finite number >= 0", ("query", "threshold"))
    if not 1 <= window <= MAX_WINDOW:
        raise InvalidInput(f"window must be between 1 and {MAX_WINDOW}", ("query", "window"))
    if not (math.isfinite(most_changed) and 0 <= most_changed <= 1):
        raise InvalidInput("most_changed must lie in [0, 1]", ("query", "most_changed"))
    catalog = snapshot.catalog
    objects = (range(len(catalog.objects)) if object_id is None
               else [catalog.index_of_object(object_id, ("query", "object"))])
    standing = {item: int(count) for item, count in session.execute(
        select(DemonstrationRow.object_id, func.count())
        .where(DemonstrationRow.retracted_at.is_(None))
        .group_by(DemonstrationRow.object_id))}
    answers = []
    for m in objects:
        found, subjects = object_agreement(session, snapshot, m)
        item = catalog.objects[m].id
        answers.append(ObjectProgressPublic(
            object=item, demonstrations=standing.get(item, 0), subjects=subjects,
            stopping=_stopping(session, snapshot, m, batch, threshold, window, most_changed),
            agreement=agreement_summary(compared_parent_sets(snapshot, found))))
    return answers


def entropy_report(
    snapshot: LabSnapshot, *, object_id: str, bins: int = 10
) -> EntropyReportPublic:
    """H' (eq. 19) of every parent set of the object decided by either policy, binned."""
    if not 1 <= bins <= MAX_BINS:
        raise InvalidInput(f"bins must be between 1 and {MAX_BINS}", ("query", "bins"))
    m = snapshot.catalog.index_of_object(object_id, ("query", "object"))
    prior = snapshot.model.object_policy("initial", m)
    posterior = snapshot.model.object_policy("learned", m)
    mask = prior.decided | posterior.decided
    h = entropy_histograms(entropies(prior.q[None]).normalized[0][mask],
                           entropies(posterior.q[None]).normalized[0][mask], bins)
    return EntropyReportPublic(
        object=object_id, parent_sets=h.parent_sets, changed=h.changed, increased=h.increased,
        initial=HistogramPublic(edges=h.edges.tolist(), counts=h.initial.tolist()),
        learned=HistogramPublic(edges=h.edges.tolist(), counts=h.learned.tolist()),
        difference=HistogramPublic(edges=h.difference_edges.tolist(),
                                   counts=h.difference.tolist()))


def plan_changes(
    snapshot: LabSnapshot, *, object_id: str, limit: int = 50
) -> list[PlanChangePublic]:
    """The (start, goal) pairs whose plan differs between initial and learned policy.

    Largest change first.
    """
    if not 1 <= limit <= MAX_PLAN_CHANGES:
        raise InvalidInput(f"limit must be between 1 and {MAX_PLAN_CHANGES}", ("query", "limit"))
    m = snapshot.catalog.index_of_object(object_id, ("query", "object"))
    model, catalog = snapshot.model, snapshot.catalog
    changed = ranked_by_shift(changed_best_plans(
        model.object_policy("initial", m).q, model.object_policy("learned", m).q,
        model.success[m], model.horizon))
    return [PlanChangePublic(
        start=catalog.grasps[c.start].id, goal=catalog.grasps[c.goal].id,
        initial=None if c.initial is None else public_sequence(catalog, c.initial, m),
        learned=None if c.learned is None else public_sequence(catalog, c.learned, m))
        for c in changed[:limit]]


def subject_counts(
    session: Session, *, object_id: str | None = None
) -> list[SubjectCountPublic]:
    """Demonstrations per subject (optionally for one object), most first."""
    retracted = DemonstrationRow.retracted_at.is_not(None)
    query = select(
        DemonstrationRow.subject,
        func.count().filter(~retracted),
        func.count().filter(retracted),
    ).group_by(DemonstrationRow.subject)
    if object_id is not None:
        query = query.where(DemonstrationRow.object_id == object_id)
    rows = [SubjectCountPublic(subject=subject, demonstrations=int(standing),
                               retracted=int(gone))
            for subject, standing, gone in session.execute(query)]
    return sorted(rows, key=lambda r: (-r.demonstrations, -r.retracted, r.subject))
