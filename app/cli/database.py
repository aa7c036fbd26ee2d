"""`inhand db`: migrations and integrity of the lab database."""

from __future__ import annotations

import typer

from app.cli.common import DatabaseOption, JsonOption, print_json, resolve_url
from app.db.engine import session_scope
from app.db.migrate import upgrade as migrate_upgrade
from app.services.integrity import count_differences
from app.services.setup import prepare_database

app = typer.Typer(help="Migrate and check the lab database.", no_args_is_help=True)


@app.command()
def upgrade(database_url: DatabaseOption = None) -> None:
    """Migrate the database to the newest schema and seed it if it is empty."""
    url = resolve_url(database_url)
    seeded = prepare_database(url)
    typer.echo(f"{url}: at head{', seeded' if seeded else ''}")


@app.command()
def check(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """Recount the demonstration log; exit 1 if the stored counts differ."""
    url = resolve_url(database_url)
    migrate_upgrade(url)
    with session_scope(url, snapshot=True) as session:
        differences = count_differences(session)
    if as_json:
        print_json({"ok": not differences, "differences": differences})
    elif differences:
        typer.echo(f"{len(differences)} count(s) differ from the recount of the log:")
        for d in differences:
            typer.echo(f"  {d.object} state {d.state} goal {d.goal} action {d.action}: "
                       f"stored {d.stored}, recount {d.recounted}")
    else:
        typer.echo("counts agree with the demonstration log")
    if differences:
        raise typer.Exit(1)
