"""`inhand lab settings`: show or change the lab settings, as PUT /settings does."""

from __future__ import annotations

from typing import Annotated

import typer

from app.cli.common import DatabaseOption, JsonOption, open_lab, print_json, user_errors
from app.db.engine import session_scope
from app.db.repository import read_hyperparameters
from app.model.active.strategies import QUEUE_STRATEGIES
from app.services.lab import hyperparameters


def settings(
    query_strategy: Annotated[str | None, typer.Option(
        metavar="STRATEGY", help=f"Strategy ranking the Record queue and the Progress advice: "
        f"{', '.join(QUEUE_STRATEGIES)}.", show_default=False)] = None,
    horizon: Annotated[int | None, typer.Option(metavar="D",
                                                help="Horizon D (transitions per plan).",
                                                show_default=False)] = None,
    prior_strength: Annotated[float | None, typer.Option(
        metavar="H", help="Default prior strength h_i (eq. 17).", show_default=False)] = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Show the lab settings, or change those given.

    The model is rebuilt on the next read."""
    url, _ = open_lab(database_url)
    changes = {"query_strategy": query_strategy, "horizon": horizon,
               "prior_strength": prior_strength}
    with user_errors(), session_scope(url, write=True) as session:
        if any(value is not None for value in changes.values()):
            found = hyperparameters.update(session=session, **changes)
        else:
            found = read_hyperparameters(session)
    if as_json:
        print_json(found)
        return
    for name, value in found.model_dump().items():
        typer.echo(f"{name}: {value}")

