"""The robot's own experience: recording executions and what they teach about p_ijm (paper V).

Each execution is one attempt at a transition with an object. The snapshot keeps their successes
and failures; the robot's model (Beta posterior per p_ijm with the expert class as prior mean,
`app.model.robot`) is built from them on first use, once per revision, and serves `policy=robot`.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.repository import bump_revision
from app.db.tables import ExecutionRow
from app.model.robot import Execution, success_posterior
from app.services.auth import Identity, log_write
from app.services.demonstrations import MAX_NOTES_LENGTH, clean_label
from app.services.errors import InvalidInput
from app.services.lab_cache import LabCache
from app.services.lab_state import LabSnapshot


@dataclass(frozen=True, slots=True)
class TransitionEstimate:
    """What the robot's executions say about one transition of an object (grasp ids): the
    expert's p, the Beta(alpha, beta) posterior, its mean p and standard deviation."""

    object: str
    from_grasp: int
    to_grasp: int
    successes: int
    failures: int
    p_expert: float
    alpha: float
    beta: float
    p: float
    sd: float


def record(
    *,
    session: Session,
    cache: LabCache,
    object_id: str,
    start: int,
    end: int,
    success: bool,
    notes: str = "",
    identity: Identity | None = None,
) -> ExecutionRow:
    """Store one execution and log the write; the cache learns of it when the session commits."""
    catalog = cache.current().catalog
    object_index = catalog.object_index(object_id, ("body", "object"))
    start_index = catalog.grasp_index(start, ("body", "from"))
    end_index = catalog.grasp_index(end, ("body", "to"))
    if start_index == end_index:
        raise InvalidInput("an execution moves between two different grasps (a hold never "
                           "fails, eq. 8)", ("body", "to"))
    notes = clean_label(notes, "notes", False, MAX_NOTES_LENGTH)  # the log's rules
    revision = bump_revision(session)
    row = ExecutionRow(object_id=object_id, from_grasp=start, to_grasp=end, success=success,
                       created_at=datetime.now(UTC), notes=notes,
                       token_id=identity.token_id if identity else None)
    session.add(row)
    session.flush()
    log_write(session, identity, "execution.record",
              f"{object_id} {start}-{end} {'success' if success else 'failure'}")
    cache.advance_robot_after_commit(
        session, revision, Execution(object_index, start_index, end_index, success))
    return row


def list_page(
    session: Session, *, object_id: str | None = None, offset: int = 0, limit: int = 50
) -> tuple[list[ExecutionRow], int]:
    """A page of executions, newest first, and how many match in all."""
    query = select(ExecutionRow)
    if object_id is not None:
        query = query.where(ExecutionRow.object_id == object_id)
    total = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    rows = session.scalars(query.order_by(ExecutionRow.id.desc()).offset(offset).limit(limit))
    return list(rows), int(total)


def estimates(snapshot: LabSnapshot, *, object_id: str | None = None) -> list[TransitionEstimate]:
    """The posterior of every transition the robot has tried (of one object if given), by
    object, from and to."""
    catalog, hyper = snapshot.catalog, snapshot.hyperparameters
    tried = snapshot.robot.successes + snapshot.robot.failures > 0
    if object_id is not None:
        keep = np.zeros(tried.shape[0], dtype=bool)
        keep[catalog.object_index(object_id, ("query", "object"))] = True
        tried &= keep[:, None, None]
    posterior = success_posterior(snapshot.model.success, snapshot.robot.successes,
                                  snapshot.robot.failures, hyper.robot_prior_strength)
    mean, sd = posterior.mean, np.sqrt(posterior.variance)
    grasps, objects = catalog.grasps, catalog.objects
    return [
        TransitionEstimate(
            object=objects[m].id, from_grasp=grasps[i].id, to_grasp=grasps[j].id,
            successes=int(snapshot.robot.successes[m, i, j]),
            failures=int(snapshot.robot.failures[m, i, j]),
            p_expert=float(snapshot.model.success[m, i, j]), alpha=float(posterior.alpha[m, i, j]),
            beta=float(posterior.beta[m, i, j]), p=float(mean[m, i, j]), sd=float(sd[m, i, j]),
        )
        for m, i, j in zip(*np.nonzero(tried))
    ]
