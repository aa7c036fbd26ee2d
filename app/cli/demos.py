"""`inhand demo`: record, list, retract and import demonstrations (`demo next`: what to record).

A sequence is written as the lab stores and exports it, grasp numbers joined by '-'
(22-24-29), in `demo add --sequence` as in the CSV of `demo import`: a comma would split a
CSV row's columns."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    NotesOption,
    ObjectFilterOption,
    ObjectOption,
    command_group,
    open_lab,
    print_json,
    print_table,
    right,
    user_errors,
)
from app.db.engine import session_scope
from app.errors import InvalidInput
from app.services.csv_cells import restore
from app.services.limits import MAX_NAME_LENGTH
from app.services.recording import demonstrations

app = command_group("Record demonstrations and choose what to record next.")


@app.command()
def add(
    object: ObjectOption,
    sequence: Annotated[str, typer.Option(
        "--sequence", metavar="GRASPS", help="Grasp numbers joined by '-', e.g. 22-24-29.")],
    subject: Annotated[str, typer.Option(
        "--subject", metavar="SUBJECT",
        help=f"Subject id (at most {MAX_NAME_LENGTH} characters).")],
    notes: NotesOption = "",
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Record one demonstration."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        recording = demonstrations.Recording(
            object, demonstrations.parse_sequence(sequence), subject, notes=notes,
            operator="cli")
        recorded = demonstrations.record(session=session, cache=cache, recording=recording)
    if as_json:
        print_json(recorded)
        return
    typer.echo(f"demonstration {recorded.id}: {demonstrations.format_sequence(recorded.grasps)} "
               f"on {object}, {len(recorded.updated)} parent set(s) updated")
    for u in recorded.novel:
        typer.echo(f"  novel: {u.state} -> {u.action} (goal {u.goal}) the expert called impossible")


@app.command("list")
def list_command(
    object: ObjectFilterOption = None,
    subject: Annotated[str | None, typer.Option("--subject", metavar="SUBJECT",
                                                help="Only this subject's.")] = None,
    limit: Annotated[int, typer.Option("--limit", metavar="N", help="How many.")] = 50,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """List demonstrations, newest first."""
    url, _ = open_lab(database_url)
    with session_scope(url, snapshot=True) as session:
        page = demonstrations.list_page(
            session, demonstrations.DemonstrationFilter(object_id=object, subject=subject),
            limit=limit)
    if as_json:
        print_json(page)
        return
    typer.echo(f"{page.total} demonstration(s)")
    print_table([right("id"), "object", "sequence", "subject", "created (UTC)", "retracted"],
                ([item.id, item.object, demonstrations.format_sequence(item.sequence),
                  item.subject, f"{item.created_at:%Y-%m-%d %H:%M:%S}",
                  "retracted" if item.retracted_at else ""] for item in page.items))


@app.command()
def retract(
    demonstration_id: Annotated[int, typer.Argument(metavar="ID", help="Demonstration id.")],
    database_url: DatabaseOption = None,
) -> None:
    """Retract a demonstration: its counts go, its record stays."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        demonstrations.retract(session=session, cache=cache, demonstration_id=demonstration_id)
    typer.echo(f"demonstration {demonstration_id} retracted")


@app.command("import")
def import_command(
    path: Annotated[Path, typer.Argument(
        metavar="FILE", help="CSV with columns object, sequence (22-24-29), subject "
        "and optionally notes.",
        exists=True, dir_okay=False)],
    database_url: DatabaseOption = None,
) -> None:
    """Import a CSV of demonstrations: all rows or none.

    Bad rows are named by their line."""
    url, cache = open_lab(database_url)
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    missing = {"object", "sequence", "subject"} - set(rows[0] if rows else {})
    if missing:
        typer.echo(f"error: {path}: missing column(s) {', '.join(sorted(missing))}", err=True)
        raise typer.Exit(2)
    with user_errors():
        recordings = []
        for line, row in enumerate(rows, start=2):
            try:
                sequence = demonstrations.parse_sequence(row["sequence"] or "")
            except InvalidInput as error:
                raise InvalidInput(f"{path}:{line}: {error.message}", error.location) from None
            recordings.append(demonstrations.Recording(
                row["object"].strip(), sequence, restore(row["subject"] or ""),
                restore(row.get("notes") or ""), "import"))
        try:
            with session_scope(url, write=True) as session:
                demonstrations.record_batch(session=session, cache=cache, recordings=recordings)
        except InvalidInput as error:  # at ("body", "recordings", index, field...)
            index = error.location[2] if len(error.location) > 2 else 0
            line = int(index) + 2
            message = error.message.split(": ", 1)[-1]
            raise InvalidInput(f"{path}:{line}: {message}", error.location[3:]) from None
    typer.echo(f"imported {len(rows)} demonstration(s) from {path}")
