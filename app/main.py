"""The FastAPI application: REST API under /api/v1, operator pages under /, OpenAPI at /docs."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI, Request
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DBAPIError, OperationalError

from app.api.deps import require_reader
from app.api.middleware import BodySizeLimit, SecurityHeaders
from app.api.routes import (
    advice,
    catalog,
    claims,
    demonstrations,
    executions,
    health,
    planning,
    policy,
    queries,
    tokens,
)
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


def _database_unavailable(_request: Request, error: Exception) -> JSONResponse:
    """Locked, full or unreachable database: 503, nothing was committed, retrying is safe."""
    reason = str(getattr(error, "orig", error)).splitlines()[0][:200]
    return JSONResponse(
        status_code=503, headers={"Retry-After": "1"},
        content={"detail": [{"loc": [], "msg": f"database unavailable ({reason}); nothing was "
                             "stored, retry shortly", "type": "Unavailable"}]},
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
    app.add_exception_handler(OperationalError, _database_unavailable)
    app.add_exception_handler(DBAPIError, _database_unavailable)
    readable = [Depends(require_reader)]
    for module in (catalog, planning, queries, policy, advice):
        app.include_router(module.router, prefix=API_PREFIX, dependencies=readable)
    for module in (demonstrations, claims, tokens, health, executions):
        app.include_router(module.router, prefix=API_PREFIX)
    app.add_middleware(SecurityHeaders)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["GET", "POST", "PUT", "DELETE"],
                           allow_headers=["Authorization", "Content-Type", "Idempotency-Key"])
    return app
