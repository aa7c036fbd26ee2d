"""The stored lab read into arrays, and the revision every model-changing write bumps.

Arrays are indexed by position in a catalog: grasps ordered by id, objects by their stored
position (`services.catalog.Catalog`). Each reader makes one query.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import Connection, func, select, update
from sqlalchemy.orm import Session

from app.db.tables import (
    ALL_OBJECTS,
    CountRow,
    ExecutionRow,
    HyperparametersRow,
    PriorStrengthOverrideRow,
    TransitionClassRow,
    TransitionOverrideRow,
)
from app.model.mdp import DEFAULT_HORIZON
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.model.robot import DEFAULT_EXECUTION_PRIOR_STRENGTH
from app.model.taxonomy import PAPER_CLASS_PROBABILITIES, Grasp, GraspObject, TransitionClass

#: Array code of each expert class; index into Hyperparameters.class_probabilities.
CLASS_CODES = {TransitionClass.IMPOSSIBLE: 0, TransitionClass.COMPLEX: 1, TransitionClass.EASY: 2}
CLASS_OF_CODE = {code: cls for cls, code in CLASS_CODES.items()}


class CatalogOrder(Protocol):
    """The order the arrays follow: the catalog's grasps and objects."""

    @property
    def grasps(self) -> Sequence[Grasp]: ...

    @property
    def objects(self) -> Sequence[GraspObject]: ...


class Hyperparameters(BaseModel):
    """Horizon D, the probability of each expert class, the default prior strength h_i and the
    strength of the expert's guess of each p_ijm against the robot's executions."""

    model_config = ConfigDict(frozen=True)

    horizon: int
    p_easy: float
    p_complex: float
    p_impossible: float
    prior_strength: float
    robot_prior_strength: float = Field(
        description="imaginary trials behind the expert's guess of each p_ijm (Beta prior)")

    @classmethod
    def paper_defaults(cls) -> Hyperparameters:
        """The paper's: D = 5 (II-A), easy 0.8 / complex 0.2 / impossible 0 (III-A.1),
        h_i = 30 (IV), and the default strength of the robot's Beta prior (V)."""
        p = PAPER_CLASS_PROBABILITIES
        return cls(horizon=DEFAULT_HORIZON, p_easy=p[TransitionClass.EASY],
                   p_complex=p[TransitionClass.COMPLEX], p_impossible=p[TransitionClass.IMPOSSIBLE],
                   prior_strength=DEFAULT_PRIOR_STRENGTH,
                   robot_prior_strength=DEFAULT_EXECUTION_PRIOR_STRENGTH)

    def class_probabilities(self) -> NDArray[np.float64]:
        """(3,) probabilities in CLASS_CODES order."""
        return np.array([self.p_impossible, self.p_complex, self.p_easy])


_REVISION = select(HyperparametersRow.revision).where(HyperparametersRow.id == 1)


def read_revision(connection: Connection | Session) -> int:
    """The revision of the stored model (0 before the first write)."""
    return int(connection.execute(_REVISION).scalar() or 0)


def bump_revision(session: Session) -> int:
    """Start a model-changing write: take the writers' lock and return the new revision."""
    return int(session.execute(
        update(HyperparametersRow).where(HyperparametersRow.id == 1)
        .values(revision=HyperparametersRow.revision + 1)
        .returning(HyperparametersRow.revision)
    ).scalar_one())


def read_hyperparameters(session: Session) -> Hyperparameters:
    """The stored hyperparameters."""
    row = session.get_one(HyperparametersRow, 1)
    return Hyperparameters(horizon=row.horizon, p_easy=row.p_easy, p_complex=row.p_complex,
                           p_impossible=row.p_impossible, prior_strength=row.prior_strength,
                           robot_prior_strength=row.robot_prior_strength)


def _positions(catalog: CatalogOrder) -> tuple[dict[str, int], dict[int, int]]:
    """Array position of each object id and of each grasp id."""
    return ({o.id: m for m, o in enumerate(catalog.objects)},
            {g.id: i for i, g in enumerate(catalog.grasps)})


def read_class_codes(
    session: Session, catalog: CatalogOrder
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, N, N) class codes after overrides (per object beats all objects beats derived), which
    cells an override decided, and the (N, N) object-independent codes."""
    n_objects, n_grasps = len(catalog.objects), len(catalog.grasps)
    grasp_index = {g.id: i for i, g in enumerate(catalog.grasps)}
    object_index = {o.id: m for m, o in enumerate(catalog.objects)}
    base = np.zeros((n_grasps, n_grasps), dtype=np.int8)
    for row in session.scalars(select(TransitionClassRow)):
        base[grasp_index[row.from_grasp], grasp_index[row.to_grasp]] = CLASS_CODES[
            TransitionClass(row.transition_class)]
    codes = np.broadcast_to(base, (n_objects, n_grasps, n_grasps)).copy()
    overridden = np.zeros(codes.shape, dtype=bool)
    rows = sorted(session.scalars(select(TransitionOverrideRow)),
                  key=lambda r: r.scope != ALL_OBJECTS)  # all-objects first, per object wins
    for row in rows:
        objects = slice(None) if row.scope == ALL_OBJECTS else object_index[row.scope]
        cell = (objects, grasp_index[row.from_grasp], grasp_index[row.to_grasp])
        codes[cell] = CLASS_CODES[TransitionClass(row.transition_class)]
        overridden[cell] = True
        if row.scope == ALL_OBJECTS:
            base[cell[1:]] = codes[(0, *cell[1:])]
    return codes, overridden, base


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
    """h_i (M, N, N), axes object, state, goal: `default` unless overridden for the object or,
    winning over that, for the parent set."""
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
