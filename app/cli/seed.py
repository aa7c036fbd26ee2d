"""`inhand db derive-seed`: the derived transition table of the reviewed facts in seed_data/."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app import seed as seed_data
from app.config import get_settings


def derive(
    directory: Annotated[Path | None, typer.Option(
        "--dir", metavar="DIR",
        help="The seed_data directory (default: INHAND_SEED_DIR, else the shipped one).",
        show_default=False)] = None,
) -> None:
    """Rewrite transition_classes.csv from grasps.csv by the rules."""
    try:
        written = seed_data.derive(directory or get_settings().seed_dir)
    except seed_data.SeedDataError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"wrote {written}")
