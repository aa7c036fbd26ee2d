"""What every command shares: the database option, opening the lab, printing."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Annotated, Any, TypeVar

import typer
from pydantic import TypeAdapter
from rich import box
from rich.console import Console
from rich.measure import Measurement
from rich.progress import Progress
from rich.table import Column, Table

from app.config import get_settings
from app.errors import ServiceError
from app.services.lab.cache import LabCache, lab_cache
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_TEXT_LENGTH
from app.services.setup import prepare_database

DatabaseOption = Annotated[
    str | None,
    typer.Option("--database-url", metavar="URL", help="SQLAlchemy URL (default: "
                 "INHAND_DATABASE_URL or sqlite:///inhand.db)", show_default=False),
]
JsonOption = Annotated[bool, typer.Option("--json", help="Machine-readable JSON output.")]
ObjectOption = Annotated[str, typer.Option(
    "--object", metavar="OBJECT", help="Object id, e.g. ball.")]
ObjectFilterOption = Annotated[str | None, typer.Option(
    "--object", metavar="OBJECT", help="Only this object (default: every object).",
    show_default=False)]
NotesOption = Annotated[str, typer.Option(
    "--notes", metavar="TEXT", help=f"Free text (at most {MAX_TEXT_LENGTH} characters).")]


def command_group(summary: str) -> typer.Typer:
    """A group of commands with plain help: value names instead of type tags, one line a command.

    Each option shows the name of its value (`--object OBJECT`), not a type tag (`<str>`) as typer's
    rich panels do, and the list of commands shows each one's one-line summary.
    """
    return typer.Typer(help=summary, no_args_is_help=True, rich_markup_mode=None,
                       add_completion=False)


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


Answer = TypeVar("Answer")


def read_lab(database_url: str | None, read: Callable[[LabSnapshot], Answer]) -> Answer:
    """What `read` finds in the lab as it stands, its ServiceError a message and exit status 2."""
    _, cache = open_lab(database_url)
    with user_errors():
        return read(cache.current())


#: Serialises whatever it is given by its runtime type (models, dataclasses, datetimes).
_ANY: TypeAdapter[Any] = TypeAdapter(Any)


def print_json(value: Any) -> None:
    """Print the services' public models (and containers of them) with the API's field names."""
    typer.echo(json.dumps(_ANY.dump_python(value, mode="json", by_alias=True), indent=2))


def progress_bar() -> Progress:
    """A progress bar on stderr (stdout keeps only the command's answer), gone when done."""
    return Progress(console=Console(stderr=True), transient=True)


#: Wider than any table: the width at which a table's natural width is measured.
_UNBOUNDED = 10_000


def right(header: str) -> Column:
    """A right-aligned column (numbers)."""
    return Column(header, justify="right")


def print_table(
    columns: Sequence[str | Column], rows: Iterable[Sequence[object]], *, title: str | None = None
) -> None:
    """Print rows under their column headers, aligned, never wrapped (rich).

    Columns given as plain strings are left-aligned, `right(...)` ones right-aligned."""
    table = Table(*columns, title=title, box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False,
                  title_justify="left", highlight=False)
    for row in rows:
        table.add_row(*(str(cell) for cell in row))
    unbounded = Console(width=_UNBOUNDED)
    natural = Measurement.get(unbounded, unbounded.options, table).maximum
    Console(width=natural, highlight=False).print(table)
