"""The lab's model at one revision.

Everything behind it read from the database and built (eqs. 4-17), with the robot's experience
beside it. `lab_cache` keeps the newest per process.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np
from sqlalchemy.orm import Session

from app.db.repository import (
    Hyperparameters,
    read_counts,
    read_execution_tallies,
    read_hyperparameters,
    read_object_classes,
    read_prior_strength,
    read_revision,
)
from app.model.inference import SuccessInference, inferred_lab_model
from app.model.lab import LabModel
from app.model.robot import Execution, robot_lab_model
from app.model.transition_rules import ObjectClasses
from app.services.lab.catalog import Catalog, load_catalog
from app.services.lab.inputs import model_inputs


@dataclass(frozen=True, slots=True, eq=False)
class RobotExperience:
    """The robot's executions as successes and failures (M, N, N), and the model they give.

    Axes object, from, to; the model is `robot.robot_lab_model`'s, built on first use.
    """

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


@dataclass(frozen=True, slots=True, eq=False)
class InferredSuccess:
    """The success probabilities inferred from one revision's demonstrations, and their model.

    The model they give (`inference.inferred_lab_model`) is built on first use.
    """

    _built: list[tuple[SuccessInference, LabModel]] = field(default_factory=list, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def of(self, expert: LabModel) -> tuple[SuccessInference, LabModel]:
        """The inference and its model (built once per snapshot)."""
        with self._lock:
            if not self._built:
                self._built.append(inferred_lab_model(expert))
            return self._built[0]


@dataclass(frozen=True, slots=True)
class LabSnapshot:
    """Everything a request needs to answer from the model, at one revision."""

    revision: int
    catalog: Catalog
    hyperparameters: Hyperparameters
    classes: ObjectClasses  # every object's expert classes and the rule deciding each
    model: LabModel
    robot: RobotExperience
    # Not an init field: every snapshot, `dataclasses.replace`'s too, infers from its own model.
    inferred: InferredSuccess = field(default_factory=InferredSuccess, init=False,
                                      repr=False, compare=False)

    @property
    def class_codes(self) -> np.ndarray:
        """(M, N, N) int8, the effective expert class per object (taxonomy.CLASS_CODES)."""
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

    def inferred_model(self) -> LabModel:
        """The model of the inferred policy (paper V): P inferred from the demonstrations."""
        return self.inferred.of(self.model)[1]

    def success_inference(self) -> SuccessInference:
        """The success probabilities inferred from the demonstrations, with their spread."""
        return self.inferred.of(self.model)[0]


def load_snapshot(session: Session) -> LabSnapshot:
    """Read everything behind the model and build it (eqs. 4-17)."""
    revision = read_revision(session)
    catalog = load_catalog(session)
    hyper = read_hyperparameters(session)
    classes = read_object_classes(session, catalog)
    model = model_inputs(
        grasps=catalog.grasps, objects=catalog.objects, class_codes=classes.codes,
        hyperparameters=hyper,
        prior_strength=read_prior_strength(session, catalog, hyper.prior_strength),
        counts=read_counts(session, catalog),
    ).build()
    robot = RobotExperience(*read_execution_tallies(session, catalog))
    return LabSnapshot(revision=revision, catalog=catalog, hyperparameters=hyper,
                       classes=classes, model=model, robot=robot)
