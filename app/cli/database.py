"""`inhand db`: migrations, integrity, backup, moving a lab between databases, newer seed facts.

Adopting newer seed facts is `db reseed`.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    command_group,
    print_json,
    print_table,
    resolve_url,
    right,
    user_errors,
)
from app.config import get_settings
from app.db import transfer
from app.db.engine import session_scope
from app.db.migrate import upgrade as migrate_upgrade
from app.errors import InvalidInput
from app.seed import load_seed
from app.services import setup
from app.services.lab.cache import lab_cache
from app.services.recording.integrity import count_differences
from app.services.setup import prepare_database

app = command_group("Migrate, check, back up, dump, load and reseed the database.")

DumpFile = Annotated[Path, typer.Argument(metavar="FILE",
                                          help="JSON-lines file, or - for stdout/stdin.")]


@app.command()
def upgrade(database_url: DatabaseOption = None) -> None:
    """Migrate the database to the newest schema, seed it if empty."""
    url = resolve_url(database_url)
    seeded = prepare_database(url)
    typer.echo(f"{url}: at head{', seeded' if seeded else ''}")


@app.command()
def check(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """Recount the demonstration log; exit 1 if the counts differ."""
    url = resolve_url(database_url)
    migrate_upgrade(url)
    with session_scope(url, snapshot=True) as session:
        differences = count_differences(session)
    if as_json:
        print_json({"ok": not differences, "differences": differences})
    elif differences:
        typer.echo(f"{len(differences)} count(s) differ from the recount of the log:")
        print_table(["object", right("state"), right("goal"), right("action"), right("stored"),
                     right("recount")],
                    ([d.object, d.state, d.goal, d.action, d.stored, d.recounted]
                     for d in differences))
    else:
        typer.echo("counts agree with the demonstration log")
    if differences:
        raise typer.Exit(1)


@app.command()
def backup(
    file: Annotated[Path, typer.Argument(metavar="FILE", help="New file for the copy.")],
    database_url: DatabaseOption = None,
) -> None:
    """Copy a live SQLite database to FILE in one consistent state.

    Writers keep going while it copies."""
    with user_errors():
        result = transfer.backup_sqlite(resolve_url(database_url), file)
    typer.echo(f"backed up {result.source} to {result.target} ({result.bytes} bytes)")


def _summary(result: transfer.TransferResult) -> str:
    return (f"{sum(result.rows.values())} rows of {len(result.rows)} tables "
            f"(schema revision {result.alembic_revision})")


@app.command()
def dump(file: DumpFile, database_url: DatabaseOption = None) -> None:
    """Write every table of the lab to FILE as JSON lines.

    The dump loads into SQLite or PostgreSQL (`inhand db load`)."""
    url = resolve_url(database_url)
    with user_errors():
        if str(file) == "-":
            transfer.dump(url, sys.stdout)
            return
        transfer.check_new_file(file)
        partial = file.with_name(f".{file.name}.partial")
        try:
            with partial.open("w", encoding="utf-8") as out:
                result = transfer.dump(url, out)
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
    os.replace(partial, file)  # a file under FILE's name is always complete
    typer.echo(f"dumped {_summary(result)} to {file}")


@app.command()
def load(file: DumpFile, database_url: DatabaseOption = None) -> None:
    """Fill an empty database from a dump (migrating it first).

    A database that holds rows is refused."""
    url = resolve_url(database_url)
    with user_errors():
        if str(file) == "-":
            result = transfer.load(url, sys.stdin)
        elif not file.is_file():
            raise InvalidInput(f"no file {file}", ("file",))
        else:
            with file.open(encoding="utf-8") as lines:
                result = transfer.load(url, lines)
    lab_cache(url).clear()  # the lab at this URL is another one now
    typer.echo(f"loaded {_summary(result)} into {url}")


@app.command()
def reseed(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """Adopt the shipped seed facts; demonstrations and counts stay.

    The facts are the grasps, the objects and their parts, the infeasible grasps, the derived
    classes and the seed's overrides, replaced in one transaction; executions, settings and
    tokens stay too. Workers rebuild their models."""
    url = resolve_url(database_url)
    seed_dir = get_settings().seed_dir
    prepare_database(url, seed_dir)
    with user_errors(), session_scope(url, write=True) as session:
        result = setup.reseed(session, load_seed(seed_dir))
    if as_json:
        print_json(result)
    elif not result.changed:
        typer.echo(f"{url}: the lab already has the facts of {seed_dir}")
    else:
        typer.echo(f"{url}: replaced {', '.join(result.changed)} from {seed_dir} (revision "
                   f"{result.revision}); kept {result.kept_overrides} all-object override(s) "
                   "an admin set, and every demonstration, count and setting")
