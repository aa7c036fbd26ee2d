"""Liveness and readiness."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import SnapshotDep
from app.api.schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health)
def healthz(snapshot: SnapshotDep) -> Health:
    """OK when the database answers and the model is built."""
    return Health(status="ok", revision=snapshot.revision, database="ok")
