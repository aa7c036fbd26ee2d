"""The FastAPI application: REST API under /api/v1, operator pages under /, OpenAPI at /docs."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse

from app.api.routes import catalog, demonstrations, health, planning, policy, queries
from app.config import Settings, get_settings
from app.services.errors import ServiceError
from app.services.setup import prepare_database

API_PREFIX = "/api/v1"


def _service_error(_request: Request, error: Exception) -> JSONResponse:
    """A ServiceError in FastAPI's 422 shape: the field's location and what is allowed."""
    assert isinstance(error, ServiceError)
    return JSONResponse(
        status_code=error.status_code,
        content={"detail": [{"loc": list(error.location), "msg": error.message,
                             "type": type(error).__name__}]},
    )


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app for `settings` (default: the environment's); the database is migrated and
    seeded at start-up."""
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        prepare_database(settings.database_url, settings.seed_dir)
        yield

    app = FastAPI(
        title="inhand",
        summary="Plan and learn in-hand manipulation as sequences of Feix grasp types.",
        version="0.1.0",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.add_exception_handler(ServiceError, _service_error)
    for module in (catalog, planning, queries, demonstrations, policy, health):
        app.include_router(module.router, prefix=API_PREFIX)
    return app
