"""What every command shares: the database option, opening the lab, printing."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import typer
from pydantic_core import to_jsonable_python

from app.config import get_settings
from app.services.errors import ServiceError
from app.services.lab_cache import LabCache, lab_cache
from app.services.setup import prepare_database

DatabaseOption = Annotated[
    str | None,
    typer.Option("--database-url", help="SQLAlchemy URL (default: INHAND_DATABASE_URL or "
                 "sqlite:///inhand.db)", show_default=False),
]
JsonOption = Annotated[bool, typer.Option("--json", help="Machine-readable JSON output.")]


def resolve_url(database_url: str | None) -> str:
    """The URL given, else the setting."""
    return database_url or get_settings().database_url


def open_lab(database_url: str | None) -> tuple[str, LabCache]:
    """Migrate and seed the database if needed; return its URL and cache."""
    url = resolve_url(database_url)
    prepare_database(url, get_settings().seed_dir)
    return url, lab_cache(url)


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn a ServiceError into a message on stderr and exit status 2."""
    try:
        yield
    except ServiceError as error:
        where = ".".join(str(p) for p in error.location if p not in ("body", "query", "path"))
        typer.echo(f"error: {where + ': ' if where else ''}{error.message}", err=True)
        raise typer.Exit(2) from None


def print_json(value: Any) -> None:
    """Print the services' public models (and lists, dicts, dataclasses of them) as JSON, with
    the API's field names."""
    typer.echo(json.dumps(to_jsonable_python(value, by_alias=True), indent=2))
