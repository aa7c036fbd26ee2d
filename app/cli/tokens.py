"""`inhand token`: API tokens for stations, robots and admins."""

from __future__ import annotations

from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    command_group,
    open_lab,
    print_json,
    print_table,
    right,
    user_errors,
)
from app.db.engine import session_scope
from app.services import auth

app = command_group("Create, list and revoke API tokens.")


@app.command()
def create(
    role: Annotated[str, typer.Option("--role", metavar="ROLE", help="operator, admin or robot.")],
    name: Annotated[str, typer.Option("--name", metavar="NAME",
                                      help="Who holds it, e.g. station-1.")],
    database_url: DatabaseOption = None,
) -> None:
    """Make a token and print it once (only its hash is stored)."""
    url, _ = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        created = auth.create_token(session, name=name, role=role)
    typer.echo(created.token)
    typer.echo(f"token {created.id} ({created.role}, {created.name}): keep it now, it is not "
               "shown again", err=True)


@app.command("list")
def list_command(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """List tokens (never the tokens themselves)."""
    url, _ = open_lab(database_url)
    with session_scope(url, snapshot=True) as session:
        tokens = auth.list_tokens(session)
    if as_json:
        print_json(tokens)
        return
    print_table([right("id"), "role", "name", "created (UTC)", "state"],
                ([t.id, t.role, t.name, f"{t.created_at:%Y-%m-%d %H:%M:%S}",
                  f"revoked {t.revoked_at:%Y-%m-%d %H:%M:%S}" if t.revoked_at else "active"]
                 for t in tokens))


@app.command()
def revoke(
    token_id: Annotated[int, typer.Argument(metavar="ID",
                                            help="Token id from `inhand token list`.")],
    database_url: DatabaseOption = None,
) -> None:
    """Revoke a token: refused from the next request on."""
    url, _ = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        auth.revoke_token(session, token_id)
    typer.echo(f"token {token_id} revoked")
