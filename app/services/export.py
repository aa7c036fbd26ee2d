"""Exports of the policy tables: JSON and CSV rows, NPZ dense arrays (formats in README)."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict
from typing import Literal, get_args

import numpy as np
from pydantic import BaseModel, Field, create_model

from app.model.lab import LabModel
from app.model.taxonomy import Grasp
from app.services.catalog import ObjectPublic
from app.services.errors import InvalidInput
from app.services.lab_state import LabSnapshot
from app.services.planning import PolicyChoice, check_policy

ExportFormat = Literal["json", "csv", "npz"]
FORMATS: tuple[ExportFormat, ...] = get_args(ExportFormat)
CSV_HEADER = ("object", "state", "goal", "action", "q_initial", "count", "q_learned")
MEDIA_TYPES = {"json": "application/json", "csv": "text/csv", "npz": "application/octet-stream"}
SELECTED_COLUMN = {"initial": "q_initial", "learned": "q_learned", "robot": "q_robot"}


#: An object as the JSON export lists it: ObjectPublic without its rationale.
ExportedObjectPublic = create_model(
    "ExportedObjectPublic", __doc__="One of the lab's objects, without its rationale.",
    **{name: (field.annotation, field) for name, field in ObjectPublic.model_fields.items()
       if name != "rationale"})


class PolicyRowPublic(BaseModel):
    """One action of one non-terminal parent set: its probability under each policy and its
    count of demonstrations."""

    object: str
    state: int
    goal: int
    action: int
    q_initial: float
    count: int
    q_learned: float
    q_robot: float | None = Field(default=None, description="with policy=robot only")
    q: float = Field(description="the selected policy's: q_initial, q_learned or q_robot")


class TransitionRowPublic(BaseModel):
    """The success probability p of one possible transition of an object."""

    object: str
    from_grasp: int = Field(alias="from")
    to: int
    p: float = Field(description="the expert's p; with policy=robot the robot's learned p")
    p_expert: float | None = Field(default=None, description="with policy=robot only")
    successes: int | None = Field(default=None, description="with policy=robot only")
    failures: int | None = Field(default=None, description="with policy=robot only")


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


def _policy_columns(snapshot: LabSnapshot, robot: LabModel | None = None) -> dict[str, list]:
    """CSV_HEADER's columns (and q_robot with the robot's model) over every non-terminal parent
    set and action with q_initial > 0, an observed count (or q_robot > 0)."""
    model = snapshot.model
    n_grasps = model.n_grasps
    keep = (model.prior.q > 0) | (model.counts > 0)
    if robot is not None:
        keep |= robot.prior.q > 0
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
    if robot is not None:
        columns["q_robot"] = robot.prior.q[m, i, f, j].tolist()
    return columns


def _transition_rows(
    snapshot: LabSnapshot, robot: LabModel | None = None
) -> list[dict[str, object]]:
    """p of every possible transition; with the robot's model its learned p, beside the
    expert's and the executions behind it."""
    model = robot or snapshot.model
    success = model.success.copy()
    n_grasps = success.shape[1]
    success[:, np.arange(n_grasps), np.arange(n_grasps)] = 0.0
    grasp_ids = [g.id for g in snapshot.catalog.grasps]
    object_ids = [o.id for o in snapshot.catalog.objects]
    rows: list[dict[str, object]] = []
    for m, i, j in zip(*np.nonzero(success > 0)):
        row: dict[str, object] = {"object": object_ids[m], "from": grasp_ids[i],
                                  "to": grasp_ids[j], "p": float(success[m, i, j])}
        if robot is not None:
            row.update(p_expert=float(snapshot.model.success[m, i, j]),
                       successes=int(snapshot.robot.successes[m, i, j]),
                       failures=int(snapshot.robot.failures[m, i, j]))
        rows.append(row)
    return rows


def export_json(snapshot: LabSnapshot, policy: str = "learned") -> bytes:
    """The `inhand-policy` JSON document, version 1; each policy row's `q` is the selected
    policy's (`q_initial`, `q_learned` or, for `robot`, `q_robot`, then also a column)."""
    name = check_policy(policy)
    robot = snapshot.robot_model() if name == "robot" else None
    columns = _policy_columns(snapshot, robot)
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
        "transitions": _transition_rows(snapshot, robot),
        "policy": rows,
    }
    return json.dumps(document, separators=(",", ":")).encode()


def export_csv(snapshot: LabSnapshot) -> bytes:
    """The policy rows as CSV with header object,state,goal,action,q_initial,count,q_learned."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    columns = _policy_columns(snapshot)
    writer.writerows(zip(*(columns[name] for name in CSV_HEADER)))
    return buffer.getvalue().encode()


def export_npz(snapshot: LabSnapshot) -> bytes:
    """The dense arrays (axes documented in README), compressed."""
    model = snapshot.model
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
        return export_csv(snapshot)
    return export_npz(snapshot)
