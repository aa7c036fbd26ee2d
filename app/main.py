"""The FastAPI application: REST API under /api/v1, operator pages under /, OpenAPI at /docs."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import InterfaceError, OperationalError

from app.api.deps import require_reader
from app.api.middleware import BodySizeLimit, QueryTextGuard, SecurityHeaders
from app.api.routes import (
    advice,
    catalog,
    claims,
    demonstration_log,
    demonstrations,
    executions,
    glove,
    health,
    planning,
    policy,
    progress,
    queries,
    tokens,
    viewer,
)
from app.config import Settings, get_settings
from app.services.errors import ServiceError
from app.services.glove_mapping import load_mapping
from app.services.setup import prepare_database
from app.viewer.sessions import ViewerHub, viser_client_dir
from app.viewer.thumbnail_cache import ThumbnailCache

API_PREFIX = "/api/v1"


def _service_error(_request: Request, error: Exception) -> JSONResponse:
    """A ServiceError in FastAPI's 422 shape: the field's location and what is allowed."""
    assert isinstance(error, ServiceError)
    return JSONResponse(
        status_code=error.status_code,
        content={"detail": [{"loc": list(error.location), "msg": error.message,
                             "type": type(error).__name__}]},
    )


def _invalid_request(_request: Request, error: Exception) -> JSONResponse:
    """FastAPI's 422 without echoing the input back (it may not even be encodable, e.g. a lone
    surrogate, and it may be large): where the problem is and what is allowed."""
    assert isinstance(error, RequestValidationError)
    detail = [{"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")),
               "type": str(e.get("type", ""))} for e in error.errors()]
    return JSONResponse(status_code=422, content={"detail": detail})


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
    async def lifespan(running: FastAPI) -> AsyncIterator[None]:
        prepare_database(settings.database_url, settings.seed_dir)
        if settings.viewer_port:
            running.state.viewer = ViewerHub.start(host=settings.host, port=settings.viewer_port)
        try:
            yield
        finally:
            if running.state.viewer is not None:
                running.state.viewer.stop()
                running.state.viewer = None

    app = FastAPI(
        title="inhand",
        summary="Plan and learn in-hand manipulation as sequences of Feix grasp types.",
        version="0.1.0",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.viewer = None  # the ViewerHub while the app runs with a 3D viewer
    app.state.thumbnails = ThumbnailCache(settings.cache_dir / "thumbnails")
    app.state.glove_mapping = load_mapping(settings.glove_mapping)
    app.add_exception_handler(ServiceError, _service_error)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    app.add_exception_handler(OperationalError, _database_unavailable)
    app.add_exception_handler(InterfaceError, _database_unavailable)
    readable = [Depends(require_reader)]
    for module in (catalog, planning, queries, policy, progress, viewer, advice):
        app.include_router(module.router, prefix=API_PREFIX, dependencies=readable)
    # demonstration_log's /demonstrations/export.csv must come before /demonstrations/{id}.
    for module in (demonstration_log, demonstrations, claims, tokens, health, executions, glove):
        app.include_router(module.router, prefix=API_PREFIX)
    app.mount("/viewer/client", StaticFiles(directory=viser_client_dir(), html=True),
              name="viewer-client")
    app.mount("/", StaticFiles(directory=settings.static_dir, html=True), name="pages")
    app.add_middleware(SecurityHeaders)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes,
                       larger={f"{API_PREFIX}{path}": settings.max_stream_bytes
                               for path in glove.STREAM_PATHS})
    app.add_middleware(QueryTextGuard)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["GET", "POST", "PUT", "DELETE"],
                           allow_headers=["Authorization", "Content-Type", "Idempotency-Key"])
    return app
