"""`inhand seed`: the reviewed facts in seed_data/ and their derived transition table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app import seed as seed_data
from app.config import get_settings

app = typer.Typer(help="The reviewed seed facts in seed_data/.", no_args_is_help=True)


@app.command()
def derive(
    directory: Annotated[Path | None, typer.Option(
        "--dir", help="The seed_data directory (default: INHAND_SEED_DIR, else the shipped one).",
        show_default=False)] = None,
) -> None:
    """Rewrite transition_classes.csv from grasps.csv by the rules in model/transition_rules.py."""
    try:
        written = seed_data.derive(directory or get_settings().seed_dir)
    except seed_data.SeedDataError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"wrote {written}")
