"""The robot's own experience: recording executions and what they teach about p_ijm (paper V).

Each execution is one attempt at a transition with an object. The snapshot keeps their successes
and failures; the robot's model (Beta posterior per p_ijm with the expert class as prior mean,
`app.model.robot`) is built from them on first use, once per revision, and serves `policy=robot`.
"""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
from pydantic import BaseModel, Field
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.repository import bump_revision
from app.db.tables import ExecutionRow
from app.errors import InvalidInput
from app.model.robot import Execution, success_posterior
from app.services.auth import Identity, log_write
from app.services.lab.cache import LabCache
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_TEXT_LENGTH, clean_text
from app.services.public import FromGrasp, Page, ToGrasp


class ExecutionPublic(BaseModel):
    """One attempt of the robot at the transition from -> to with an object."""

    id: int
    object: str
    from_grasp: FromGrasp
    to_grasp: ToGrasp
    success: bool
    notes: str
    created_at: datetime

    @classmethod
    def from_row(cls, row: ExecutionRow) -> ExecutionPublic:
        """The public form of a stored execution."""
        return cls(id=row.id, object=row.object_id, from_grasp=row.from_grasp,
                   to_grasp=row.to_grasp, success=row.success, notes=row.notes,
                   created_at=row.created_at)


class ExecutionPage(Page[ExecutionPublic]):
    """A page of executions, newest first, and how many match in all."""


class TransitionEstimatePublic(BaseModel):
    """What the robot's executions say about one transition of an object (grasp ids).

    The expert's p, the Beta(alpha, beta) posterior, its mean p and standard deviation.
    """

    object: str
    from_grasp: FromGrasp
    to_grasp: ToGrasp
    successes: int
    failures: int
    p_expert: float = Field(description="the expert class's p (0 if ruled out for the object)")
    alpha: float
    beta: float
    p: float = Field(description="posterior mean of p_ijm, Beta(alpha, beta)")
    sd: float = Field(description="posterior standard deviation of p_ijm")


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
) -> ExecutionPublic:
    """Store one execution and log the write; the cache learns of it when the session commits."""
    catalog = cache.current().catalog
    object_index = catalog.index_of_object(object_id, ("body", "object"))
    start_index = catalog.index_of_grasp(start, ("body", "from"))
    end_index = catalog.index_of_grasp(end, ("body", "to"))
    if start_index == end_index:
        raise InvalidInput("an execution moves between two different grasps (a hold never "
                           "fails, eq. 8)", ("body", "to"))
    notes = clean_text(notes, "notes", limit=MAX_TEXT_LENGTH)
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
    return ExecutionPublic.from_row(row)


def list_page(
    session: Session, *, object_id: str | None = None, offset: int = 0, limit: int = 50
) -> ExecutionPage:
    """A page of executions, newest first, and how many match in all."""
    query = select(ExecutionRow)
    if object_id is not None:
        query = query.where(ExecutionRow.object_id == object_id)
    total = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    rows = session.scalars(query.order_by(ExecutionRow.id.desc()).offset(offset).limit(limit))
    return ExecutionPage(items=[ExecutionPublic.from_row(r) for r in rows], total=int(total),
                         offset=offset, limit=limit)


def estimates(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[TransitionEstimatePublic]:
    """The posterior of every transition the robot has tried, of one object if given.

    By object, from and to.
    """
    catalog, hyper = snapshot.catalog, snapshot.hyperparameters
    tried = snapshot.robot.successes + snapshot.robot.failures > 0
    if object_id is not None:
        keep = np.zeros(tried.shape[0], dtype=bool)
        keep[catalog.index_of_object(object_id, ("query", "object"))] = True
        tried &= keep[:, None, None]
    posterior = success_posterior(snapshot.model.success, snapshot.robot.successes,
                                  snapshot.robot.failures, hyper.robot_prior_strength)
    mean, sd = posterior.mean, np.sqrt(posterior.variance)
    grasps, objects = catalog.grasps, catalog.objects
    return [
        TransitionEstimatePublic(
            object=objects[m].id, from_grasp=grasps[i].id, to_grasp=grasps[j].id,
            successes=int(snapshot.robot.successes[m, i, j]),
            failures=int(snapshot.robot.failures[m, i, j]),
            p_expert=float(snapshot.model.success[m, i, j]), alpha=float(posterior.alpha[m, i, j]),
            beta=float(posterior.beta[m, i, j]), p=float(mean[m, i, j]), sd=float(sd[m, i, j]),
        )
        for m, i, j in zip(*np.nonzero(tried))
    ]
