"""The stored lab read into arrays, and the revision every model-changing write bumps.

Arrays are indexed by position in a catalog: grasps ordered by id, objects by their stored
position (`services.lab.catalog.Catalog`). Each reader makes one query.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import Connection, func, select, update
from sqlalchemy.orm import Session

from app.db.driver_errors import driver_errors
from app.db.tables import (
    ALL_OBJECTS,
    CountRow,
    ExecutionRow,
    HyperparametersRow,
    PriorStrengthOverrideRow,
    TransitionClassRow,
    TransitionOverrideRow,
)
from app.model.active.strategies import DEFAULT_QUEUE_STRATEGY, QueryStrategy
from app.model.mdp import DEFAULT_HORIZON
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.model.robot import DEFAULT_EXECUTION_PRIOR_STRENGTH
from app.model.taxonomy import (
    PAPER_CLASS_PROBABILITIES,
    Grasp,
    GraspObject,
    Movement,
    TransitionClass,
    probability_of_code,
)
from app.model.transition_rules import ObjectClasses, TransitionRule, object_classes
from app.seed import CHANGE_SEPARATOR, GRASP_SEPARATOR, MOVEMENT_SEPARATOR


class CatalogOrder(Protocol):
    """The order the arrays follow: the catalog's grasps and objects."""

    @property
    def grasps(self) -> Sequence[Grasp]: ...

    @property
    def objects(self) -> Sequence[GraspObject]: ...


class Hyperparameters(BaseModel):
    """Horizon D, the expert class probabilities, the default prior strength h_i and the robot's.

    The robot's: the strength of the expert's guess of each p_ijm against the robot's executions.
    """

    model_config = ConfigDict(frozen=True)

    horizon: int
    p_easy: float
    p_complex: float
    p_impossible: float
    prior_strength: float
    robot_prior_strength: float = Field(
        description="imaginary trials behind the expert's guess of each p_ijm (Beta prior)")
    query_strategy: QueryStrategy = Field(
        default=DEFAULT_QUEUE_STRATEGY,
        description="the strategy ranking the Record queue, /queries and the Progress advice")

    @classmethod
    def paper_defaults(cls) -> Hyperparameters:
        """The paper's hyperparameters and the robot prior's and query strategy's defaults.

        D = 5 (II-A), easy 0.8 / complex 0.2 / impossible 0 (III-A.1), h_i = 30 (IV), the default
        strength of the robot's Beta prior (V) and the default query strategy (not the paper's
        entropy: docs/learning.md).
        """
        p = PAPER_CLASS_PROBABILITIES
        return cls(horizon=DEFAULT_HORIZON, p_easy=p[TransitionClass.EASY],
                   p_complex=p[TransitionClass.COMPLEX], p_impossible=p[TransitionClass.IMPOSSIBLE],
                   prior_strength=DEFAULT_PRIOR_STRENGTH,
                   robot_prior_strength=DEFAULT_EXECUTION_PRIOR_STRENGTH)

    def class_probabilities(self) -> NDArray[np.float64]:
        """(3,) the probability of each class code (index: taxonomy.CLASS_CODES)."""
        return probability_of_code({TransitionClass.EASY: self.p_easy,
                                    TransitionClass.COMPLEX: self.p_complex,
                                    TransitionClass.IMPOSSIBLE: self.p_impossible})


_BUMP_REVISION = (
    "UPDATE hyperparameters SET revision = revision + 1 WHERE id = 1 RETURNING revision")

#: The stored model revision (also read raw by `db.revision_probe`).
REVISION_QUERY = select(HyperparametersRow.revision).where(HyperparametersRow.id == 1)


def read_revision(connection: Connection | Session) -> int:
    """The revision of the stored model (0 before the first write)."""
    return int(connection.execute(REVISION_QUERY).scalar() or 0)


def bump_revision(session: Session) -> int:
    """Start a model-changing write: take the writers' lock and return the new revision.

    The first statement of every model-changing write, in the session's transaction (not
    committed): on PostgreSQL it takes the writers' row lock, so nothing else changes the model
    until this transaction ends. It goes straight to the DB-API cursor, as the demonstrations'
    writes do (`db.demonstration_write`): built through SQLAlchemy it costs ten times the
    statement itself.
    """
    connection = session.connection()
    with driver_errors(connection.dialect, connection.invalidate):
        cursor = connection.connection.driver_connection.cursor()
        try:
            cursor.execute(_BUMP_REVISION)
            return int(cursor.fetchone()[0])
        finally:
            cursor.close()


def subtract_counts(session: Session, decrements: Mapping[tuple[str, int, int, int], int]) -> bool:
    """N[object, state, goal, action] -= n for each ((object, state, goal, action), n).

    One UPDATE each (a retraction touches a few); False, changing nothing the caller keeps, if a
    count is missing or smaller than n (the caller rolls back).
    """
    for (m, i, f, j), n in decrements.items():
        key = ((CountRow.object_id == m) & (CountRow.state == i) & (CountRow.goal == f)
               & (CountRow.action == j) & (CountRow.count >= n))
        if session.connection().execute(
                update(CountRow).where(key).values(count=CountRow.count - n)).rowcount != 1:
            return False
    return True


def read_hyperparameters(session: Session) -> Hyperparameters:
    """The stored hyperparameters."""
    row = session.get_one(HyperparametersRow, 1)
    return Hyperparameters(horizon=row.horizon, p_easy=row.p_easy, p_complex=row.p_complex,
                           p_impossible=row.p_impossible, prior_strength=row.prior_strength,
                           robot_prior_strength=row.robot_prior_strength,
                           query_strategy=row.query_strategy)


def _positions(catalog: CatalogOrder) -> tuple[dict[str, int], dict[int, int]]:
    """Array position of each object id and of each grasp id."""
    return ({o.id: m for m, o in enumerate(catalog.objects)},
            {g.id: i for i, g in enumerate(catalog.grasps)})


def read_derived_rules(session: Session) -> dict[tuple[int, int], TransitionRule]:
    """The stored object-independent class of every (from, to) (transition_classes, III-A.1).

    With its movements and what each does, deciding rule and the grasps it must pass through.
    """
    return {
        (row.from_grasp, row.to_grasp): TransitionRule(
            TransitionClass(row.transition_class),
            tuple(Movement(m) for m in row.movements.split(MOVEMENT_SEPARATOR) if m), row.rule,
            tuple(int(g) for g in row.intermediates.split(GRASP_SEPARATOR) if g),
            tuple(c for c in row.changes.split(CHANGE_SEPARATOR) if c))
        for row in session.scalars(select(TransitionClassRow))}


#: An override to apply on top of the stored ones: (scope, from, to, class), class None
#: removing it.
OverrideChange = tuple[str, int, int, TransitionClass | None]


def read_object_classes(
    session: Session, catalog: CatalogOrder, *, change: OverrideChange | None = None
) -> ObjectClasses:
    """Every object's classes from the derived rows and the overrides, optionally after `change`.

    Decided by transition_rules.object_classes (per object beats the object rules beats all objects
    beats derived); with `change`, as they would be after it (the expert page's preview).
    """
    overrides = {(r.scope, r.from_grasp, r.to_grasp): TransitionClass(r.transition_class)
                 for r in session.scalars(select(TransitionOverrideRow))}
    if change is not None:
        scope, source, target, changed_class = change
        if changed_class is None:
            overrides.pop((scope, source, target), None)
        else:
            overrides[scope, source, target] = changed_class
    return object_classes(
        grasp_ids=[g.id for g in catalog.grasps], derived=read_derived_rules(session),
        objects=catalog.objects,
        overrides={(source, target): cls for (scope, source, target), cls in overrides.items()
                   if scope == ALL_OBJECTS},
        object_overrides={key: cls for key, cls in overrides.items() if key[0] != ALL_OBJECTS},
    )


def read_counts(session: Session, catalog: CatalogOrder) -> NDArray[np.int64]:
    """N (M, N, N, N), axes object, state, goal, action: the stored counts (eq. 17)."""
    objects, grasps = _positions(catalog)
    n = len(grasps)
    counts = np.zeros((len(objects), n, n, n), dtype=np.int64)
    for row in session.scalars(select(CountRow).where(CountRow.count > 0)):
        counts[objects[row.object_id], grasps[row.state], grasps[row.goal],
               grasps[row.action]] = row.count
    return counts


def read_prior_strength(
    session: Session, catalog: CatalogOrder, default: float
) -> NDArray[np.float64]:
    """h_i (M, N, N), axes object, state, goal: `default` unless overridden.

    Overridden for the object or, winning over that, for the parent set.
    """
    objects, grasps = _positions(catalog)
    n = len(grasps)
    strength = np.full((len(objects), n, n), default, dtype=np.float64)
    rows = sorted(session.scalars(select(PriorStrengthOverrideRow)), key=lambda r: r.state != 0)
    for row in rows:  # whole-object overrides first, parent-set overrides win
        m = objects[row.object_id]
        if row.state == 0:
            strength[m] = row.prior_strength
        else:
            strength[m, grasps[row.state], grasps[row.goal]] = row.prior_strength
    return strength


def read_execution_tallies(
    session: Session, catalog: CatalogOrder
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The robot's successes and failures (M, N, N), axes object, from, to."""
    objects, grasps = _positions(catalog)
    n = len(grasps)
    successes = np.zeros((len(objects), n, n), dtype=np.int64)
    failures = np.zeros_like(successes)
    columns = (ExecutionRow.object_id, ExecutionRow.from_grasp, ExecutionRow.to_grasp,
               ExecutionRow.success)
    for object_id, start, end, success, count in session.execute(
            select(*columns, func.count()).group_by(*columns)):
        tally = successes if success else failures
        tally[objects[object_id], grasps[start], grasps[end]] += count
    return successes, failures
