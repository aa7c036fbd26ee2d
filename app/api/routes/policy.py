"""Exports of the learned policy tables and the hyperparameters behind them."""

from __future__ import annotations

from fastapi import APIRouter, Response

from app.api.contract import error_responses
from app.api.deps import Admin, CacheDep, SnapshotDep, WriteSessionDep
from app.api.schemas import HyperparametersUpdate, PriorStrengthCreate
from app.api.strict_json import StrictJsonRoute
from app.db.repository import Hyperparameters
from app.services import export
from app.services.export import ExportFormat, PolicyExportPublic
from app.services.lab import hyperparameters
from app.services.planning import PolicyChoice

router = APIRouter(tags=["policy"], route_class=StrictJsonRoute)


@router.get(
    "/policy/export",
    response_model=PolicyExportPublic,
    responses={200: {"description": "The tables in the format asked for", "content": {
        export.MEDIA_TYPES["csv"]: {"schema": {"type": "string"}},
        export.MEDIA_TYPES["npz"]: {"schema": {"type": "string", "format": "binary"}}}}},
)
def export_policy(
    snapshot: SnapshotDep,
    format: ExportFormat = "json",
    policy: PolicyChoice = "learned",
) -> Response:
    """The policy tables as JSON, CSV or NPZ (same files as `inhand lab export`)."""
    body = export.export(snapshot, format, policy)
    filename = f"inhand-policy-{policy}-r{snapshot.revision}.{format}"
    return Response(
        body,
        media_type=export.MEDIA_TYPES[format],
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


@router.get("/settings", response_model=Hyperparameters)
def get_settings(snapshot: SnapshotDep) -> Hyperparameters:
    """Horizon, class probabilities and the default prior strength h_i."""
    return snapshot.hyperparameters


@router.put("/settings", response_model=Hyperparameters, responses=error_responses(409))
def update_settings(
    identity: Admin, body: HyperparametersUpdate, session: WriteSessionDep
) -> Hyperparameters:
    """Change the lab settings: prior strengths, class probabilities, horizon or query strategy.

    The prior strengths are h_i and the robot's Beta prior; a change of the first three rebuilds
    the policy; the query strategy ranks the Record queue and the advice. Beyond the schema, 422
    unless p_easy > p_complex (the settings left out count as stored).
    """
    return hyperparameters.update(
        session=session, identity=identity, **body.model_dump(exclude_none=True)
    )


@router.put("/settings/prior-strength", status_code=204)
def set_prior_strength(
    identity: Admin, body: PriorStrengthCreate, session: WriteSessionDep, cache: CacheDep
) -> Response:
    """Override h_i for one object, or for one parent set (state and goal both given)."""
    hyperparameters.set_prior_strength(
        session=session,
        cache=cache,
        object_id=body.object,
        prior_strength=body.prior_strength,
        state=body.state,
        goal=body.goal,
        identity=identity,
    )
    return Response(status_code=204)
