"""Exports of the policy tables: JSON and CSV rows, NPZ dense arrays (formats in docs/api.md)."""

from __future__ import annotations

import io
import json
from dataclasses import asdict
from typing import Literal, get_args

import numpy as np
from pydantic import BaseModel, Field, create_model

from app.errors import InvalidInput
from app.model.lab import LabModel
from app.model.taxonomy import Grasp
from app.services.csv_cells import csv_bytes
from app.services.lab.catalog import ObjectPublic
from app.services.lab.state import LabSnapshot
from app.services.planning import PolicyChoice, check_policy

ExportFormat = Literal["json", "csv", "npz"]
FORMATS: tuple[ExportFormat, ...] = get_args(ExportFormat)
CSV_HEADER = ("object", "state", "goal", "action", "q_initial", "count", "q_learned")
MEDIA_TYPES = {"json": "application/json", "csv": "text/csv", "npz": "application/octet-stream"}
SELECTED_COLUMN = {"initial": "q_initial", "learned": "q_learned", "robot": "q_robot",
                   "inferred": "q_inferred"}


#: An object as the JSON export lists it: ObjectPublic without its rationale.
ExportedObjectPublic = create_model(
    "ExportedObjectPublic", __doc__="One of the lab's objects, without its rationale.",
    **{name: (field.annotation, field) for name, field in ObjectPublic.model_fields.items()
       if name != "rationale"})


class PolicyRowPublic(BaseModel):
    """One action of one non-terminal parent set.

    Its probability under each policy and its count of demonstrations.
    """

    object: str
    state: int
    goal: int
    action: int
    q_initial: float
    count: int
    q_learned: float
    q_robot: float | None = Field(default=None, description="with policy=robot only")
    q_inferred: float | None = Field(default=None, description="with policy=inferred only")
    q: float = Field(description="the selected policy's: q_initial, q_learned, q_robot or "
                                 "q_inferred")


class TransitionRowPublic(BaseModel):
    """The success probability p of one possible transition of an object."""

    object: str
    from_grasp: int = Field(alias="from")
    to: int
    p: float = Field(description="the expert's p; with policy=robot the robot's learned p, "
                                 "with policy=inferred the p inferred from the demonstrations")
    p_expert: float | None = Field(default=None, description="with policy=robot or inferred")
    successes: int | None = Field(default=None, description="with policy=robot only")
    failures: int | None = Field(default=None, description="with policy=robot only")
    p_low: float | None = Field(default=None, description="with policy=inferred only: the "
                                "lower bound of p's 95 % interval")
    p_high: float | None = Field(default=None, description="with policy=inferred only: the "
                                 "upper bound of p's 95 % interval")
    disagrees: bool | None = Field(default=None, description="with policy=inferred only: the "
                                   "expert's p lies outside the interval")


class PolicyExportPublic(BaseModel):
    """The `inhand-policy` JSON document (`export_json`), version 1."""

    format: Literal["inhand-policy"]
    version: Literal[1]
    horizon: int
    prior_strength: float
    robot_prior_strength: float
    selected_policy: PolicyChoice
    revision: int
    grasps: list[Grasp]
    objects: list[ExportedObjectPublic]  # type: ignore[valid-type]
    transitions: list[TransitionRowPublic]
    policy: list[PolicyRowPublic]


def _derived_model(snapshot: LabSnapshot, name: str) -> LabModel | None:
    """The model whose P replaces the expert's for a policy (robot, inferred), else None."""
    if name == "robot":
        return snapshot.robot_model()
    if name == "inferred":
        return snapshot.inferred_model()
    return None


def _policy_columns(
    snapshot: LabSnapshot, derived: LabModel | None = None, column: str = ""
) -> dict[str, list]:
    """CSV_HEADER's columns over every non-terminal parent set and action worth a row.

    And `column`, q of a derived model's initial policy, with one; a row for each action with
    q_initial > 0, an observed count (or the derived q > 0).
    """
    model = snapshot.model
    n_grasps = model.n_grasps
    keep = (model.prior.q > 0) | (model.counts > 0)
    if derived is not None:
        keep |= derived.prior.q > 0
    keep[:, np.arange(n_grasps), np.arange(n_grasps), :] = False
    m, i, f, j = np.nonzero(keep)
    grasp_ids = np.array([g.id for g in snapshot.catalog.grasps])
    object_ids = [o.id for o in snapshot.catalog.objects]
    columns = {
        "object": [object_ids[x] for x in m], "state": grasp_ids[i].tolist(),
        "goal": grasp_ids[f].tolist(), "action": grasp_ids[j].tolist(),
        "q_initial": model.prior.q[m, i, f, j].tolist(), "count": model.counts[m, i, f, j].tolist(),
        "q_learned": model.learned.q[m, i, f, j].tolist(),
    }
    if derived is not None:
        columns[column] = derived.prior.q[m, i, f, j].tolist()
    return columns


def _transition_rows(
    snapshot: LabSnapshot, name: str, derived: LabModel | None = None
) -> list[dict[str, object]]:
    """p of every possible transition.

    With a derived model its p, beside the expert's and what it was learned from: the robot's
    executions, or (inferred) the 95 % interval and whether the demonstrations disagree with the
    expert.
    """
    model = derived or snapshot.model
    success = model.success.copy()
    n_grasps = success.shape[1]
    success[:, np.arange(n_grasps), np.arange(n_grasps)] = 0.0
    grasp_ids = [g.id for g in snapshot.catalog.grasps]
    object_ids = [o.id for o in snapshot.catalog.objects]
    if name == "inferred":
        inference = snapshot.success_inference()
        low, high = inference.interval()
        disagrees = inference.disagrees(snapshot.model.success)
    rows: list[dict[str, object]] = []
    for m, i, j in zip(*np.nonzero(success > 0)):
        row: dict[str, object] = {"object": object_ids[m], "from": grasp_ids[i],
                                  "to": grasp_ids[j], "p": float(success[m, i, j])}
        if derived is not None:
            row["p_expert"] = float(snapshot.model.success[m, i, j])
        if name == "robot":
            row.update(successes=int(snapshot.robot.successes[m, i, j]),
                       failures=int(snapshot.robot.failures[m, i, j]))
        if name == "inferred":
            row.update(p_low=float(low[m, i, j]), p_high=float(high[m, i, j]),
                       disagrees=bool(disagrees[m, i, j]))
        rows.append(row)
    return rows


def export_json(snapshot: LabSnapshot, policy: str = "learned") -> bytes:
    """The `inhand-policy` JSON document, version 1.

    Each policy row's `q` is the selected policy's (`q_initial`, `q_learned` or, for `robot` and
    `inferred`, `q_robot` and `q_inferred`, then also a column).
    """
    name = check_policy(policy)
    derived = _derived_model(snapshot, name)
    columns = _policy_columns(snapshot, derived, SELECTED_COLUMN[name])
    rows = [dict(zip(columns, values)) for values in zip(*columns.values())]
    for row in rows:
        row["q"] = row[SELECTED_COLUMN[name]]
    document = {
        "format": "inhand-policy",
        "version": 1,
        "horizon": snapshot.model.horizon,
        "prior_strength": snapshot.hyperparameters.prior_strength,
        "robot_prior_strength": snapshot.hyperparameters.robot_prior_strength,
        "selected_policy": name,
        "revision": snapshot.revision,
        "grasps": [asdict(g) for g in snapshot.catalog.grasps],
        "objects": [ObjectPublic.from_object(o).model_dump(exclude={"rationale"})
                    for o in snapshot.catalog.objects],
        "transitions": _transition_rows(snapshot, name, derived),
        "policy": rows,
    }
    return json.dumps(document, separators=(",", ":")).encode()


def export_csv(snapshot: LabSnapshot, policy: str = "learned") -> bytes:
    """The policy rows as CSV with header object,state,goal,action,q_initial,count,q_learned.

    And q_robot or q_inferred last for those policies.
    """
    name = check_policy(policy)
    derived = _derived_model(snapshot, name)
    header = CSV_HEADER if derived is None else (*CSV_HEADER, SELECTED_COLUMN[name])
    columns = _policy_columns(snapshot, derived, SELECTED_COLUMN[name])
    return csv_bytes(header, zip(*(columns[column] for column in header)))


def export_npz(snapshot: LabSnapshot, policy: str = "learned") -> bytes:
    """The dense arrays (axes documented in docs/api.md), compressed.

    For the robot and inferred policies also success_X and q_X of their model (X the policy),
    and for inferred the standard deviation of logit p (success_inferred_logit_sd, 0 where p is
    not inferred).
    """
    name = check_policy(policy)
    derived = _derived_model(snapshot, name)
    model = snapshot.model
    extra = {}
    if derived is not None:
        extra = {f"success_{name}": derived.success, f"q_{name}": derived.prior.q}
    if name == "inferred":
        extra["success_inferred_logit_sd"] = snapshot.success_inference().logit_sd
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        grasp_ids=np.array([g.id for g in snapshot.catalog.grasps]),
        object_ids=np.array([o.id for o in snapshot.catalog.objects]),
        horizon=np.array(model.horizon),
        success=model.success,
        q_initial=model.prior.q,
        status_initial=model.prior.status,
        counts=model.counts,
        prior_strength=model.prior_strength,
        q_learned=model.learned.q,
        status_learned=model.learned.status,
        **extra,
    )
    return buffer.getvalue()


def export(snapshot: LabSnapshot, fmt: str, policy: str = "learned") -> bytes:
    """The export in one of FORMATS."""
    if fmt not in FORMATS:
        raise InvalidInput(f"unknown format {fmt!r}; allowed: {', '.join(FORMATS)}",
                           ("query", "format"))
    if fmt == "json":
        return export_json(snapshot, policy)
    if fmt == "csv":
        return export_csv(snapshot, policy)
    return export_npz(snapshot, policy)
