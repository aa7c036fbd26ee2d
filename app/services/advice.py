"""Advice for the lab, per object: when to stop recording (expected information gain still on
offer, `app.model.stopping`) and where subjects disagree (Jensen-Shannon divergence of their
posteriors, `app.model.agreement`), in ids for the API."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.tables import DemonstrationRow
from app.model.agreement import SubjectAgreement, subject_agreement
from app.model.stopping import DEFAULT_STOP_THRESHOLD, stopping_advice
from app.model.strategies import PAPER_BATCH
from app.services.errors import InvalidInput
from app.services.integrity import standing_observations
from app.services.lab_state import LabSnapshot

MAX_BATCH = 1000
MAX_LIMIT = 10000


@dataclass(frozen=True, slots=True)
class QueryKey:
    """A query (parent set) of an object, in grasp ids."""

    start: int
    goal: int


@dataclass(frozen=True, slots=True)
class Stopping:
    """Expected information gain (nats) of the best next query and of the next batch, and
    whether to stop (the best gain below the threshold, or nothing left to ask)."""

    best_query: QueryKey | None
    best_gain: float
    batch: list[QueryKey]
    batch_size: int
    batch_gain: float
    threshold: float
    stop: bool


@dataclass(frozen=True, slots=True)
class ParentSetAgreement:
    """How far apart the subjects who demonstrated a parent set are: the weighted JSD of their
    posteriors (nats, 0 when they agree), how many they are and how often they recorded it."""

    start: int
    goal: int
    subjects: int
    observations: int
    divergence: float


@dataclass(frozen=True, slots=True)
class AgreementSummary:
    """Parent sets demonstrated by two or more subjects, their mean and largest JSD, and the
    most disputed one (None when no parent set was compared)."""

    compared_parent_sets: int
    mean_divergence: float
    max_divergence: float
    most_disputed: ParentSetAgreement | None


@dataclass(frozen=True, slots=True)
class ObjectProgress:
    """One object's recording so far (standing demonstrations, distinct subjects), when to
    stop, and how much its subjects agree."""

    object: str
    demonstrations: int
    subjects: int
    stopping: Stopping
    agreement: AgreementSummary


@dataclass(frozen=True, slots=True)
class AgreementReport:
    """Per parent set of an object demonstrated by two or more subjects, most disputed first."""

    object: str
    subjects: int
    parent_sets: list[ParentSetAgreement]


def _subject_counts(
    session: Session, snapshot: LabSnapshot, object_id: str
) -> NDArray[np.int64]:
    """Each subject's counts (S, N, N, N), axes subject, state, goal, action, recounted from
    the object's standing demonstrations."""
    index = {g.id: i for i, g in enumerate(snapshot.catalog.grasps)}
    n = len(index)
    per_subject: dict[str, NDArray[np.int64]] = {}
    for subject, (_, state, goal, action) in standing_observations(session, object_id):
        counts = per_subject.setdefault(subject, np.zeros((n, n, n), dtype=np.int64))
        counts[index[state], index[goal], index[action]] += 1
    return (np.stack(list(per_subject.values())) if per_subject
            else np.zeros((0, n, n, n), dtype=np.int64))


def _agreement(
    session: Session, snapshot: LabSnapshot, object_index: int
) -> tuple[SubjectAgreement, int]:
    """The subjects' agreement on every parent set of one object, and how many subjects."""
    model = snapshot.model
    counts = _subject_counts(session, snapshot, snapshot.catalog.objects[object_index].id)
    if counts.shape[0] == 0:  # nobody demonstrated anything: nothing to compare
        shape = model.prior_status.shape[1:]
        none = np.zeros(shape, dtype=np.int64)
        return SubjectAgreement(divergence=np.zeros(shape), subjects=none, observations=none), 0
    found = subject_agreement(model.object_policy("initial", object_index), counts,
                              model.prior_strength[object_index])
    return found, int(counts.shape[0])


def _compared(snapshot: LabSnapshot, found: SubjectAgreement) -> list[ParentSetAgreement]:
    """The parent sets two or more subjects demonstrated, largest divergence first."""
    grasps = snapshot.catalog.grasps
    states, goals = np.nonzero(found.compared)
    order = np.lexsort((goals, states, -found.divergence[states, goals]))
    return [ParentSetAgreement(start=grasps[i].id, goal=grasps[f].id,
                               subjects=int(found.subjects[i, f]),
                               observations=int(found.observations[i, f]),
                               divergence=float(found.divergence[i, f]))
            for i, f in zip(states[order], goals[order])]


def agreement(
    session: Session, snapshot: LabSnapshot, *, object_id: str, limit: int = MAX_LIMIT
) -> AgreementReport:
    """Per parent set of the object, how much the subjects who demonstrated it disagree."""
    if not 1 <= limit <= MAX_LIMIT:
        raise InvalidInput(f"limit must be between 1 and {MAX_LIMIT}", ("query", "limit"))
    m = snapshot.catalog.object_index(object_id, ("query", "object"))
    found, subjects = _agreement(session, snapshot, m)
    return AgreementReport(object=object_id, subjects=subjects,
                           parent_sets=_compared(snapshot, found)[:limit])


def _stopping(snapshot: LabSnapshot, object_index: int, batch: int, threshold: float) -> Stopping:
    advice = stopping_advice(snapshot.model, object_index, batch=batch, threshold=threshold)
    grasps = snapshot.catalog.grasps
    queries = [QueryKey(grasps[i].id, grasps[f].id) for i, f in advice.batch]
    return Stopping(best_query=queries[0] if queries else None, best_gain=advice.best_gain,
                    batch=queries, batch_size=batch, batch_gain=advice.batch_gain,
                    threshold=advice.threshold, stop=advice.stop)


def _summary(compared: list[ParentSetAgreement]) -> AgreementSummary:
    divergences = [c.divergence for c in compared]
    return AgreementSummary(
        compared_parent_sets=len(compared),
        mean_divergence=float(np.mean(divergences)) if compared else 0.0,
        max_divergence=max(divergences, default=0.0),
        most_disputed=compared[0] if compared else None,
    )


def progress(
    session: Session,
    snapshot: LabSnapshot,
    *,
    object_id: str | None = None,
    batch: int = PAPER_BATCH,
    threshold: float | None = None,
    default_threshold: float = DEFAULT_STOP_THRESHOLD,
) -> list[ObjectProgress]:
    """Per object (or the one given), in catalog order: demonstrations so far, stopping advice
    below `threshold` (default: the lab's `default_threshold`) and the subjects' agreement."""
    threshold = default_threshold if threshold is None else threshold
    if not 1 <= batch <= MAX_BATCH:
        raise InvalidInput(f"batch must be between 1 and {MAX_BATCH}", ("query", "batch"))
    if not (math.isfinite(threshold) and threshold >= 0):
        raise InvalidInput("threshold must be a finite number >= 0", ("query", "threshold"))
    catalog = snapshot.catalog
    objects = (range(len(catalog.objects)) if object_id is None
               else [catalog.object_index(object_id, ("query", "object"))])
    standing = {item: int(count) for item, count in session.execute(
        select(DemonstrationRow.object_id, func.count())
        .where(DemonstrationRow.retracted_at.is_(None))
        .group_by(DemonstrationRow.object_id))}
    answers = []
    for m in objects:
        found, subjects = _agreement(session, snapshot, m)
        item = catalog.objects[m].id
        answers.append(ObjectProgress(
            object=item, demonstrations=standing.get(item, 0), subjects=subjects,
            stopping=_stopping(snapshot, m, batch, threshold),
            agreement=_summary(_compared(snapshot, found))))
    return answers
