"""The FastAPI application: REST API under /api/v1, operator pages under /, OpenAPI at /docs."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles

from app.api.answers import MemoisedReads
from app.api.contract import operation_id, path_methods, serve_contract
from app.api.deps import require_reader
from app.api.errors import add_error_handlers
from app.api.middleware import AllowedMethods, BodySizeLimit, QueryTextGuard, SecurityHeaders
from app.api.routes import (
    agreement,
    catalog,
    claims,
    demonstration_log,
    demonstrations,
    glove,
    graph,
    health,
    pages,
    planning,
    policy,
    progress,
    queries,
    robot,
    skips,
    subjects,
    tokens,
    viewer,
)
from app.config import Settings, get_settings
from app.services.glove.mapping import load_mapping
from app.services.lab.cache import lab_cache
from app.services.setup import prepare_database
from app.viewer.sessions import ViewerHub
from app.viewer.thumbnail_cache import ThumbnailCache

API_PREFIX = "/api/v1"


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app for `settings` (default: the environment's).

    The database is migrated and seeded at start-up.
    """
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
        generate_unique_id_function=operation_id,
    )
    app.state.settings = settings
    app.state.viewer = None  # the ViewerHub while the app runs with a 3D viewer
    app.state.thumbnails = ThumbnailCache(settings.cache_dir / "thumbnails")
    app.state.glove_mapping = load_mapping(settings.glove_mapping)
    add_error_handlers(app)
    readable = [Depends(require_reader)]
    for module in (catalog, planning, queries, policy, progress, graph, agreement, viewer):
        app.include_router(module.router, prefix=API_PREFIX, dependencies=readable)
    # demonstration_log's /demonstrations/export.csv must come before /demonstrations/{id}.
    # robot's /robot/estimates asks for a reader itself (its /executions need tokens).
    for module in (demonstration_log, demonstrations, claims, skips, subjects, tokens, health,
                   robot, glove):
        app.include_router(module.router, prefix=API_PREFIX)
    app.include_router(viewer.client_router)
    serve_contract(app, read_access=settings.read_access,
                   catalog=lambda: lab_cache(settings.database_url).current().catalog)
    app.include_router(pages.router)
    app.mount("/", StaticFiles(directory=settings.static_dir), name="static")
    app.add_middleware(AllowedMethods, paths=path_methods(app))
    # Memoised answers (GETs of GET paths) get the security headers and limits too.
    app.add_middleware(MemoisedReads, database_url=settings.database_url,
                       open_reads=settings.read_access == "open")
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
