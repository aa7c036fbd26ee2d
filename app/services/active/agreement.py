"""Where subjects disagree, per object.

The Jensen-Shannon divergence of the posteriors of the subjects who demonstrated each parent set
(`app.model.agreement`), in ids for the API.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, Field
from sqlalchemy.orm import Session

from app.errors import InvalidInput
from app.model.agreement import SubjectAgreement, subject_agreement
from app.services.lab.state import LabSnapshot
from app.services.recording.integrity import standing_observations

MAX_LIMIT = 10000


class ParentSetAgreementPublic(BaseModel):
    """How far apart the subjects who demonstrated a parent set are.

    The weighted JSD of their posteriors, how many they are and how often they recorded it.
    """

    start: int
    goal: int
    subjects: int
    observations: int
    divergence: float = Field(description="weighted Jensen-Shannon divergence of the subjects' "
                                          "posteriors (nats; 0 when they agree)")


class AgreementSummaryPublic(BaseModel):
    """How many parent sets several subjects demonstrated, their mean and largest JSD.

    Also the most disputed parent set (None when no parent set was compared).
    """

    compared_parent_sets: int = Field(description="parent sets demonstrated by >= 2 subjects")
    mean_divergence: float
    max_divergence: float
    most_disputed: ParentSetAgreementPublic | None


class AgreementPublic(BaseModel):
    """Per parent set of an object demonstrated by two or more subjects, most disputed first."""

    object: str
    subjects: int
    parent_sets: list[ParentSetAgreementPublic]


def _subject_counts(
    session: Session, snapshot: LabSnapshot, object_id: str
) -> NDArray[np.int64]:
    """Each subject's counts (S, N, N, N), recounted from the object's standing demonstrations.

    Axes subject, state, goal, action.
    """
    index = {g.id: i for i, g in enumerate(snapshot.catalog.grasps)}
    n = len(index)
    per_subject: dict[str, NDArray[np.int64]] = {}
    for subject, (_, state, goal, action) in standing_observations(session, object_id):
        counts = per_subject.setdefault(subject, np.zeros((n, n, n), dtype=np.int64))
        counts[index[state], index[goal], index[action]] += 1
    return (np.stack(list(per_subject.values())) if per_subject
            else np.zeros((0, n, n, n), dtype=np.int64))


def object_agreement(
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


def compared_parent_sets(
    snapshot: LabSnapshot, found: SubjectAgreement
) -> list[ParentSetAgreementPublic]:
    """The parent sets two or more subjects demonstrated, largest divergence first."""
    grasps = snapshot.catalog.grasps
    states, goals = np.nonzero(found.compared)
    order = np.lexsort((goals, states, -found.divergence[states, goals]))
    return [ParentSetAgreementPublic(start=grasps[i].id, goal=grasps[f].id,
                                     subjects=int(found.subjects[i, f]),
                                     observations=int(found.observations[i, f]),
                                     divergence=float(found.divergence[i, f]))
            for i, f in zip(states[order], goals[order])]


def agreement_summary(compared: list[ParentSetAgreementPublic]) -> AgreementSummaryPublic:
    """The count, mean and largest divergence of the compared parent sets, and the first."""
    divergences = [c.divergence for c in compared]
    return AgreementSummaryPublic(
        compared_parent_sets=len(compared),
        mean_divergence=float(np.mean(divergences)) if compared else 0.0,
        max_divergence=max(divergences, default=0.0),
        most_disputed=compared[0] if compared else None,
    )


def agreement(
    session: Session, snapshot: LabSnapshot, *, object_id: str, limit: int = MAX_LIMIT
) -> AgreementPublic:
    """Per parent set of the object, how much the subjects who demonstrated it disagree."""
    if not 1 <= limit <= MAX_LIMIT:
        raise InvalidInput(f"limit must be between 1 and {MAX_LIMIT}", ("query", "limit"))
    m = snapshot.catalog.index_of_object(object_id, ("query", "object"))
    found, subjects = object_agreement(session, snapshot, m)
    return AgreementPublic(object=object_id, subjects=subjects,
                           parent_sets=compared_parent_sets(snapshot, found)[:limit])
