"""Exports of the policy tables: JSON and CSV rows, NPZ dense arrays (formats in README)."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict

import numpy as np

from app.services.errors import InvalidInput
from app.services.lab_state import LabSnapshot
from app.services.planning import check_policy

FORMATS = ("json", "csv", "npz")
CSV_HEADER = ("object", "state", "goal", "action", "q_initial", "count", "q_learned")
MEDIA_TYPES = {"json": "application/json", "csv": "text/csv", "npz": "application/octet-stream"}


def _policy_rows(snapshot: LabSnapshot) -> list[tuple[str, int, int, int, float, int, float]]:
    """Every non-terminal parent set and action with q_initial > 0 or an observed count."""
    model = snapshot.model
    n_grasps = model.n_grasps
    keep = (model.prior.q > 0) | (model.counts > 0)
    keep[:, np.arange(n_grasps), np.arange(n_grasps), :] = False
    m, i, f, j = np.nonzero(keep)
    grasp_ids = np.array([g.id for g in snapshot.catalog.grasps])
    object_ids = [o.id for o in snapshot.catalog.objects]
    return list(zip(
        [object_ids[x] for x in m], grasp_ids[i].tolist(), grasp_ids[f].tolist(),
        grasp_ids[j].tolist(), model.prior.q[m, i, f, j].tolist(),
        model.counts[m, i, f, j].tolist(), model.learned.q[m, i, f, j].tolist(),
    ))


def _transition_rows(snapshot: LabSnapshot) -> list[dict[str, object]]:
    success = snapshot.model.success.copy()
    n_grasps = success.shape[1]
    success[:, np.arange(n_grasps), np.arange(n_grasps)] = 0.0
    grasp_ids = [g.id for g in snapshot.catalog.grasps]
    object_ids = [o.id for o in snapshot.catalog.objects]
    return [{"object": object_ids[m], "from": grasp_ids[i], "to": grasp_ids[j],
             "p": float(success[m, i, j])} for m, i, j in zip(*np.nonzero(success > 0))]


def export_json(snapshot: LabSnapshot, policy: str = "learned") -> bytes:
    """The `inhand-policy` JSON document, version 1; each policy row's `q` is the selected
    policy's (`q_initial` or `q_learned`)."""
    name = check_policy(policy)
    selected = "q_learned" if name == "learned" else "q_initial"
    rows = [dict(zip(CSV_HEADER, row)) for row in _policy_rows(snapshot)]
    for row in rows:
        row["q"] = row[selected]
    document = {
        "format": "inhand-policy",
        "version": 1,
        "horizon": snapshot.model.horizon,
        "prior_strength": snapshot.hyperparameters.prior_strength,
        "selected_policy": name,
        "revision": snapshot.revision,
        "grasps": [asdict(g) for g in snapshot.catalog.grasps],
        "objects": [{"id": o.id, "name": o.name, "shape": o.shape, "size": o.size,
                     "infeasible_grasps": sorted(o.infeasible_grasps)}
                    for o in snapshot.catalog.objects],
        "transitions": _transition_rows(snapshot),
        "policy": rows,
    }
    return json.dumps(document, separators=(",", ":")).encode()


def export_csv(snapshot: LabSnapshot) -> bytes:
    """The policy rows as CSV with header object,state,goal,action,q_initial,count,q_learned."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    writer.writerows(_policy_rows(snapshot))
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
