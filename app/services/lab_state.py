"""The lab's model as of the last committed write: loaded from the database, cached per
process, and advanced in place of a rebuild when this process itself records a demonstration or
a robot execution (the robot's model is then built again on first use, once per revision).

Every write that changes the model bumps `hyperparameters.revision` in its own transaction.
A request compares the stored revision with the cached one; a difference it did not make
itself (another worker, another host, an override) triggers a full rebuild.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
from sqlalchemy import func, select, update
from sqlalchemy.orm import Session

from app.db.engine import get_engine, on_commit, session_scope
from app.db.tables import (
    CountRow,
    ExecutionRow,
    HyperparametersRow,
    PriorStrengthOverrideRow,
    TransitionClassRow,
    TransitionOverrideRow,
)
from app.model.lab import LabModel, build_lab_model
from app.model.learning import Observation
from app.model.robot import Execution, robot_lab_model
from app.model.taxonomy import (
    Movement,
    ObjectClasses,
    TransitionClass,
    TransitionRule,
    object_classes,
)
from app.seed import MOVEMENT_SEPARATOR
from app.services.catalog import Catalog, load_catalog

ALL_OBJECTS = "*"


@dataclass(frozen=True, slots=True)
class Hyperparameters:
    """Horizon D, the probability of each expert class, the default prior strength h_i and the
    strength of the expert's guess of each p_ijm against the robot's executions."""

    horizon: int
    p_easy: float
    p_complex: float
    p_impossible: float
    prior_strength: float
    robot_prior_strength: float

    def class_probabilities(self) -> np.ndarray:
        """(3,) probabilities in taxonomy.CLASS_CODES order."""
        return np.array([self.p_impossible, self.p_complex, self.p_easy])


@dataclass(frozen=True, slots=True, eq=False)
class RobotExperience:
    """The robot's executions as successes and failures (M, N, N), axes object, from, to, and
    the model they give (`robot.robot_lab_model`), built on first use."""

    successes: np.ndarray
    failures: np.ndarray
    _built: list[LabModel] = field(default_factory=list, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def model(self, expert: LabModel, strength: float) -> LabModel:
        """The robot's model from the expert's P (built once; demonstrations do not change it)."""
        with self._lock:
            if not self._built:
                self._built.append(
                    robot_lab_model(expert, self.successes, self.failures, strength))
            return self._built[0]

    def with_execution(self, execution: Execution) -> RobotExperience:
        """The experience after one more execution (its model not yet built)."""
        successes, failures = self.successes.copy(), self.failures.copy()
        tally = successes if execution.success else failures
        tally[execution.object_index, execution.start, execution.end] += 1
        return RobotExperience(successes, failures)


@dataclass(frozen=True, slots=True)
class LabSnapshot:
    """Everything a request needs to answer from the model, at one revision."""

    revision: int
    catalog: Catalog
    hyperparameters: Hyperparameters
    classes: ObjectClasses  # every object's expert classes and the rule deciding each
    model: LabModel
    robot: RobotExperience

    @property
    def class_codes(self) -> np.ndarray:
        """(M, N, N) int8, the effective expert class per object (CLASS_CODES)."""
        return self.classes.codes

    @property
    def general_class_codes(self) -> np.ndarray:
        """(N, N) int8, object independent (derived, all-object overrides)."""
        return self.classes.general

    @property
    def overridden(self) -> np.ndarray:
        """(M, N, N) bool, whether an override decided the class."""
        return self.classes.overridden

    def robot_model(self) -> LabModel:
        """The model of the robot policy (paper V): P learned from the robot's executions."""
        return self.robot.model(self.model, self.hyperparameters.robot_prior_strength)


def read_hyperparameters(session: Session) -> Hyperparameters:
    """The stored hyperparameters."""
    row = session.get_one(HyperparametersRow, 1)
    return Hyperparameters(horizon=row.horizon, p_easy=row.p_easy, p_complex=row.p_complex,
                           p_impossible=row.p_impossible, prior_strength=row.prior_strength,
                           robot_prior_strength=row.robot_prior_strength)


def bump_revision(session: Session) -> int:
    """Start a model-changing write: take the writers' lock and return the new revision."""
    return int(session.execute(
        update(HyperparametersRow).where(HyperparametersRow.id == 1)
        .values(revision=HyperparametersRow.revision + 1)
        .returning(HyperparametersRow.revision)
    ).scalar_one())


def _classes(session: Session, catalog: Catalog) -> ObjectClasses:
    """Every object's classes from the derived rows and the overrides (taxonomy.object_classes:
    per object beats the object rules beats all objects beats derived)."""
    derived = {
        (row.from_grasp, row.to_grasp): TransitionRule(
            TransitionClass(row.transition_class),
            tuple(Movement(m) for m in row.movements.split(MOVEMENT_SEPARATOR) if m), row.rule,
            tuple(int(g) for g in row.intermediates.split())) for row in session.scalars(
                select(TransitionClassRow))}
    overrides = list(session.scalars(select(TransitionOverrideRow)))
    return object_classes(
        grasp_ids=[g.id for g in catalog.grasps], derived=derived, objects=catalog.objects,
        overrides={(r.from_grasp, r.to_grasp): TransitionClass(r.transition_class)
                   for r in overrides if r.scope == ALL_OBJECTS},
        object_overrides={(r.scope, r.from_grasp, r.to_grasp): TransitionClass(r.transition_class)
                          for r in overrides if r.scope != ALL_OBJECTS},
    )


def _counts(session: Session, catalog: Catalog) -> np.ndarray:
    n_objects, n_grasps = len(catalog.objects), len(catalog.grasps)
    grasp_index = {g.id: i for i, g in enumerate(catalog.grasps)}
    object_index = {o.id: m for m, o in enumerate(catalog.objects)}
    counts = np.zeros((n_objects, n_grasps, n_grasps, n_grasps), dtype=np.int64)
    for row in session.scalars(select(CountRow).where(CountRow.count > 0)):
        counts[object_index[row.object_id], grasp_index[row.state], grasp_index[row.goal],
               grasp_index[row.action]] = row.count
    return counts


def _prior_strength(session: Session, catalog: Catalog, default: float) -> np.ndarray:
    n_objects, n_grasps = len(catalog.objects), len(catalog.grasps)
    grasp_index = {g.id: i for i, g in enumerate(catalog.grasps)}
    object_index = {o.id: m for m, o in enumerate(catalog.objects)}
    strength = np.full((n_objects, n_grasps, n_grasps), default, dtype=np.float64)
    rows = sorted(session.scalars(select(PriorStrengthOverrideRow)), key=lambda r: r.state != 0)
    for row in rows:  # whole-object overrides first, parent-set overrides win
        m = object_index[row.object_id]
        if row.state == 0:
            strength[m] = row.prior_strength
        else:
            strength[m, grasp_index[row.state], grasp_index[row.goal]] = row.prior_strength
    return strength


def _robot_experience(session: Session, catalog: Catalog) -> RobotExperience:
    n_objects, n_grasps = len(catalog.objects), len(catalog.grasps)
    grasp_index = {g.id: i for i, g in enumerate(catalog.grasps)}
    object_index = {o.id: m for m, o in enumerate(catalog.objects)}
    successes = np.zeros((n_objects, n_grasps, n_grasps), dtype=np.int64)
    failures = np.zeros_like(successes)
    columns = (ExecutionRow.object_id, ExecutionRow.from_grasp, ExecutionRow.to_grasp,
               ExecutionRow.success)
    for object_id, start, end, success, count in session.execute(
            select(*columns, func.count()).group_by(*columns)):
        tally = successes if success else failures
        tally[object_index[object_id], grasp_index[start], grasp_index[end]] += count
    return RobotExperience(successes, failures)


def load_snapshot(session: Session) -> LabSnapshot:
    """Read everything behind the model and build it (eqs. 4-17)."""
    revision = int(session.scalar(select(HyperparametersRow.revision)) or 0)
    catalog = load_catalog(session)
    hyper = read_hyperparameters(session)
    classes = _classes(session, catalog)
    feasible = np.array([[g.id not in o.infeasible_grasps for g in catalog.grasps]
                         for o in catalog.objects], dtype=bool)
    model = build_lab_model(
        transition_p=hyper.class_probabilities()[classes.codes],
        feasible=feasible,
        horizon=hyper.horizon,
        prior_strength=_prior_strength(session, catalog, hyper.prior_strength),
        counts=_counts(session, catalog),
    )
    return LabSnapshot(revision=revision, catalog=catalog, hyperparameters=hyper,
                       classes=classes,
                       model=model, robot=_robot_experience(session, catalog))


_REVISION = select(HyperparametersRow.revision).where(HyperparametersRow.id == 1)


class LabCache:
    """The newest snapshot this process knows, for one database."""

    def __init__(self, database_url: str) -> None:
        self._database_url = database_url
        self._lock = threading.Lock()
        self._snapshot: LabSnapshot | None = None

    def current(self) -> LabSnapshot:
        """The snapshot at the last committed revision (rebuilt if another writer moved it).
        The check is one plain SELECT on a pooled connection: it runs on every request."""
        with get_engine(self._database_url).connect() as connection:
            revision = int(connection.execute(_REVISION).scalar() or 0)
        with self._lock:
            if self._snapshot is not None and self._snapshot.revision == revision:
                return self._snapshot
        with session_scope(self._database_url, snapshot=True) as session:
            snapshot = load_snapshot(session)
        with self._lock:
            if self._snapshot is None or self._snapshot.revision <= snapshot.revision:
                self._snapshot = snapshot
            return self._snapshot

    def advance_after_commit(
        self, session: Session, revision: int, object_index: int,
        observed: Sequence[Observation], delta: int,
    ) -> None:
        """Once `session` commits revision `revision`, apply its observations to the cache,
        but only if the cache is exactly one revision behind (else the next read rebuilds)."""

        def advance() -> None:
            with self._lock:
                snapshot = self._snapshot
                if snapshot is None or snapshot.revision != revision - 1:
                    return
                model = snapshot.model.with_observations(object_index, observed, delta)
                self._snapshot = replace(snapshot, revision=revision, model=model)

        on_commit(session, advance)

    def advance_robot_after_commit(
        self, session: Session, revision: int, execution: Execution
    ) -> None:
        """Once `session` commits revision `revision`, add its execution to the cache (only if
        the cache is exactly one revision behind, as for demonstrations)."""

        def advance() -> None:
            with self._lock:
                snapshot = self._snapshot
                if snapshot is None or snapshot.revision != revision - 1:
                    return
                self._snapshot = replace(snapshot, revision=revision,
                                         robot=snapshot.robot.with_execution(execution))

        on_commit(session, advance)

    def clear(self) -> None:
        """Forget the snapshot (tests, or after restoring a database)."""
        with self._lock:
            self._snapshot = None


@lru_cache(maxsize=8)
def lab_cache(database_url: str) -> LabCache:
    """The process's cache for a database URL."""
    return LabCache(database_url)
