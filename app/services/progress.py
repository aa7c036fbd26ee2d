"""How the lab's learning is going: Fig. 8 histograms, changed plans (Fig. 9), demonstrations
per subject and the Grasp Transition Graph with its groups (Fig. 6), in ids for the API."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.tables import DemonstrationRow
from app.model.active import entropies
from app.model.graph import GraspGroups, find_grasp_groups, transition_adjacency
from app.model.graph_layout import group_layout
from app.model.planning import PlannedSequence
from app.model.progress import (
    EntropyHistograms,
    changed_best_plans,
    entropy_histograms,
    ranked_by_shift,
)
from app.model.taxonomy import CLASS_OF_CODE
from app.services.errors import InvalidInput
from app.services.lab_state import LabSnapshot
from app.services.planning import PlannedSequencePublic, public_sequence

MAX_BINS = 100


@dataclass(frozen=True, slots=True)
class EntropyReport:
    """Fig. 8 for one object: histograms of H' before/after learning and of their difference."""

    object: str
    histograms: EntropyHistograms


@dataclass(frozen=True, slots=True)
class PlanChange:
    """A (start, goal) whose best sequence changed through learning (grasp ids)."""

    start: int
    goal: int
    initial: PlannedSequencePublic | None
    learned: PlannedSequencePublic | None


@dataclass(frozen=True, slots=True)
class SubjectCount:
    """How many standing (not retracted) and retracted demonstrations a subject gave."""

    subject: str
    demonstrations: int
    retracted: int


@dataclass(frozen=True, slots=True)
class GraphNode:
    """A grasp in the drawing: its group ('A' for the hubs, then 'B', 'C', ...) and position."""

    id: int
    name: str
    category: str
    group: str
    x: float
    y: float


@dataclass(frozen=True, slots=True)
class GraphEdgePublic:
    """A pair of grasps with a possible transition either way, and the class each way."""

    first: int
    second: int
    forward: str
    backward: str


@dataclass(frozen=True, slots=True)
class TransitionGraph:
    """The Grasp Transition Graph of Fig. 6 (object independent) or of one object; the hubs
    (groupA) are group 'A' when there are any, the other groups follow as 'B', 'C', ..."""

    object: str | None
    hubs: list[int]
    groups: dict[str, list[int]]
    nodes: list[GraphNode]
    edges: list[GraphEdgePublic]


def entropy_report(snapshot: LabSnapshot, *, object_id: str, bins: int = 10) -> EntropyReport:
    """H' (eq. 19) of every parent set of the object decided by either policy, binned."""
    if not 1 <= bins <= MAX_BINS:
        raise InvalidInput(f"bins must be between 1 and {MAX_BINS}", ("query", "bins"))
    m = snapshot.catalog.object_index(object_id, ("query", "object"))
    model = snapshot.model
    mask = (model.prior.decided | model.learned.decided)[m]
    initial = entropies(model.prior.q[m][None]).normalized[0][mask]
    learned = entropies(model.learned.q[m][None]).normalized[0][mask]
    return EntropyReport(object=object_id,
                         histograms=entropy_histograms(initial, learned, bins))


def _public(snapshot: LabSnapshot, planned: PlannedSequence | None) -> PlannedSequencePublic | None:
    return None if planned is None else public_sequence(snapshot.catalog, planned)


def plan_changes(snapshot: LabSnapshot, *, object_id: str, limit: int = 50) -> list[PlanChange]:
    """The (start, goal) pairs whose generated plan differs between the initial and the
    learned policy, largest change first."""
    if not 1 <= limit <= 10000:
        raise InvalidInput("limit must be between 1 and 10000", ("query", "limit"))
    m = snapshot.catalog.object_index(object_id, ("query", "object"))
    model = snapshot.model
    changed = ranked_by_shift(changed_best_plans(
        model.prior.q[m], model.learned.q[m], model.success[m], model.horizon))
    grasps = snapshot.catalog.grasps
    return [PlanChange(start=grasps[c.start].id, goal=grasps[c.goal].id,
                       initial=_public(snapshot, c.initial), learned=_public(snapshot, c.learned))
            for c in changed[:limit]]


def subject_counts(session: Session, *, object_id: str | None = None) -> list[SubjectCount]:
    """Demonstrations per subject (optionally for one object), most first."""
    retracted = DemonstrationRow.retracted_at.is_not(None)
    query = select(
        DemonstrationRow.subject,
        func.count().filter(~retracted),
        func.count().filter(retracted),
    ).group_by(DemonstrationRow.subject)
    if object_id is not None:
        query = query.where(DemonstrationRow.object_id == object_id)
    rows = [SubjectCount(subject, int(standing), int(gone))
            for subject, standing, gone in session.execute(query)]
    return sorted(rows, key=lambda r: (-r.demonstrations, -r.retracted, r.subject))


def transition_graph(snapshot: LabSnapshot, *, object_id: str | None = None) -> TransitionGraph:
    """The graph of possible transitions, its groups (Fig. 6) and a layout to draw it.

    Without an object it is the object-independent graph of III-A.1, as `inhand graph` draws
    it (app/services/graph.py): expert classes with the all-object overrides, at the current
    class probabilities. With one, it is that object's graph: the grasps the object rules out
    and their transitions removed (P of II-A, eqs. 10-11)."""
    catalog = snapshot.catalog
    if object_id is None:
        codes = snapshot.general_class_codes
        possible = snapshot.hyperparameters.class_probabilities()[codes] > 0
    else:
        m = catalog.object_index(object_id, ("query", "object"))
        codes = snapshot.class_codes[m]
        possible = snapshot.model.success[m] > 0
    np.fill_diagonal(possible, False)
    adjacency = transition_adjacency(possible.astype(np.float64))
    # Grasps without any transition (ruled out for the object) are drawn apart, in no group;
    # the finder runs on the others (its ids are 1-based positions among them).
    kept = np.flatnonzero(adjacency.any(axis=1))
    found = find_grasp_groups(adjacency[np.ix_(kept, kept)])
    ids = [catalog.grasps[i].id for i in kept]
    groups = GraspGroups(tuple(ids[k - 1] for k in found.hubs),
                         tuple(tuple(ids[k - 1] for k in g) for g in found.groups))
    labels = {"A": list(groups.hubs)} if groups.hubs else {}
    for k, group in enumerate(groups.groups):
        labels[chr(ord("B") + k) if groups.hubs else chr(ord("A") + k)] = list(group)
    group_of = {grasp: label for label, members in labels.items() for grasp in members}
    positions = group_layout(groups)
    left_out = [g.id for g in catalog.grasps if g.id not in positions]
    for k, grasp in enumerate(left_out):  # a row along the bottom
        positions[grasp] = (0.04 + 0.92 * (k + 0.5) / len(left_out), 0.985)
    nodes = [GraphNode(g.id, g.name, g.category, group_of.get(g.id, ""), *positions[g.id])
             for g in catalog.grasps]
    edges = [
        GraphEdgePublic(catalog.grasps[i].id, catalog.grasps[j].id,
                        CLASS_OF_CODE[int(codes[i, j])].value if possible[i, j] else "impossible",
                        CLASS_OF_CODE[int(codes[j, i])].value if possible[j, i] else "impossible")
        for i, j in np.argwhere(np.triu(adjacency)).tolist()
    ]
    return TransitionGraph(object=object_id, hubs=list(groups.hubs), groups=labels, nodes=nodes,
                           edges=edges)
