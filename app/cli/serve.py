"""`inhand serve`: the REST API, the operator pages and the 3D viewer in one process."""

from __future__ import annotations

import os
from typing import Annotated, Any

import typer
import uvicorn
from uvicorn.config import STARTUP_FAILURE

from app.cli.common import DatabaseOption, resolve_url
from app.cli.workers import reuse_port_supported, run_workers
from app.config import get_settings
from app.db.engine import session_scope
from app.seed import SeedDataError
from app.services.auth import renew_local_admin
from app.services.glove.mapping import MappingError, load_mapping
from app.services.setup import differences_from_shipped, prepare_database

#: How long uvicorn's supervisor waits for a worker to answer its ping before replacing it: a
#: worker migrating, seeding and building the model on a busy 2-core machine takes longer than
#: uvicorn's default 5 s, and was killed and restarted in a loop.
WORKER_HEALTHCHECK_SECONDS = 60

#: The ASGI application factory the server runs (a string: workers import it themselves).
APP = "app.main:create_app"


def serve(
    host: Annotated[str, typer.Option(metavar="ADDRESS",
                                      help="Address to bind (127.0.0.1: this machine only).")] = (
        "127.0.0.1"
    ),
    port: Annotated[int, typer.Option("--port", metavar="PORT",
                                      help="HTTP port of the API and pages.")] = 8000,
    viewer_port: Annotated[int, typer.Option(metavar="PORT",
                                             help="Port of the 3D viewer; 0 runs without it.")] = (
        8080
    ),
    workers: Annotated[int, typer.Option(metavar="N",
                                         help="Worker processes (use PostgreSQL for > 1).")] = 1,
    database_url: DatabaseOption = None,
) -> None:
    """Migrate and seed the database, then serve the lab."""
    if workers > 1 and viewer_port:
        raise typer.BadParameter(
            "the 3D viewer keeps each page's view in one process: use --workers 1, or "
            "--viewer-port 0 for workers that serve the API only", param_hint="'--workers'")
    try:  # a broken glove mapping stops the start, not each request
        load_mapping(get_settings().glove_mapping)
    except MappingError as error:
        raise typer.BadParameter(str(error), param_hint="INHAND_GLOVE_MAPPING") from None
    url = resolve_url(database_url)
    seeded = prepare_database(url, get_settings().seed_dir)
    with session_scope(url, write=True) as session:
        admin_token = renew_local_admin(session)
    os.environ["INHAND_DATABASE_URL"] = url
    os.environ["INHAND_VIEWER_PORT"] = str(viewer_port)
    os.environ["INHAND_HOST"] = host
    get_settings.cache_clear()
    note = " (seeded with the Feix taxonomy and nine objects)" if seeded else ""
    typer.echo(f"inhand: database {url}{note}")
    notice = "" if seeded else _seed_notice(url)
    if notice:
        typer.echo(notice)
    typer.echo(f"inhand: open http://{host}:{port}/#token={admin_token}")
    typer.echo(
        "        to record demonstrations (that link carries this run's admin token; "
        "make station tokens with `inhand token create --role operator --name station-1`)"
    )
    typer.echo(
        f"inhand: REST API at http://{host}:{port}/api/v1, docs at http://{host}:{port}/docs"
    )
    options: dict[str, Any] = dict(
        factory=True, host=host, port=port, workers=workers, log_level="info",
        timeout_worker_healthcheck=WORKER_HEALTHCHECK_SECONDS)
    if workers > 1 and reuse_port_supported():
        try:
            run_workers(uvicorn.Config(APP, **options))
        except OSError as error:
            typer.echo(f"inhand: cannot listen on {host}:{port}: {error}", err=True)
            raise typer.Exit(STARTUP_FAILURE) from None
        return
    uvicorn.run(APP, **options)


def _seed_notice(url: str) -> str:
    """One line saying whether the lab's seed facts are the shipped ones ('' if they are)."""
    seed_dir = get_settings().seed_dir
    try:
        differing = differences_from_shipped(url, seed_dir)
    except SeedDataError as error:
        return f"inhand: cannot compare the lab with {seed_dir}: {error}"
    if not differing:
        return ""
    return (f"inhand: this lab's {', '.join(differing)} differ from {seed_dir}; "
            "`inhand db reseed` adopts the shipped facts (demonstrations, counts and your "
            "overrides stay)")

