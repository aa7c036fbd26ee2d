"""`inhand glove recognise|calibrate`: a data-glove recording (CSV `t,<channel>,...`).

Read by the same services as POST /api/v1/recognitions and /subjects/{id}/calibration."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    open_lab,
    print_json,
    print_table,
    right,
    user_errors,
)
from app.config import get_settings
from app.db.engine import session_scope
from app.errors import InvalidInput
from app.services.glove import recognition
from app.services.glove import streams as glove_streams
from app.services.glove.mapping import GloveMapping, MappingError, load_mapping
from app.services.glove.recognition import RecognitionPublic

StreamFile = Annotated[Path, typer.Argument(
    metavar="FILE", help="CSV: a header t,<channel>,... then one line per frame (t in seconds).",
    show_default=False)]
MappingOption = Annotated[Path | None, typer.Option(
    "--mapping", metavar="FILE",
    help="Glove mapping TOML (default: INHAND_GLOVE_MAPPING; without one the "
    "channels are the model's joints, in radians).", show_default=False)]


def _inputs(path: Path, mapping_path: Path | None) -> tuple[glove_streams.RawStream,
                                                             GloveMapping]:
    """The recording and the mapping; InvalidInput naming the file if either cannot be read."""
    try:
        mapping = load_mapping(mapping_path or get_settings().glove_mapping)
    except MappingError as error:
        raise InvalidInput(str(error), ("mapping",)) from None
    try:
        body = path.read_bytes()
    except OSError as error:
        raise InvalidInput(f"cannot read {path}: {error.strerror or error}", ("file",)) from None
    return glove_streams.parse_csv(body), mapping


def _print_recognition(result: RecognitionPublic, names: dict[int, str]) -> None:
    """The human-readable report of a recognition: its grounds, sequence and segments.

    What it rests on, the proposed sequence and a table of its segments with their alternatives.
    """
    templates = ("the subject's calibrated postures" if result.templates == "subject"
                 else "the stored postures")
    typer.echo(f"{result.frames} frames over {result.duration_s:.2f} s, noise about "
               f"{result.noise_deg:.1f} deg per joint; templates: {templates}"
               + (f"; object {result.object}" if result.object else ""))
    if not result.sequence:
        typer.echo(f"no sequence: {result.reason}")
    else:
        typer.echo("sequence: " + " -> ".join(str(g) for g in result.sequence))
        print_table([right("#"), right("grasp"), "name", right("from s"), right("to s"),
                     right("confidence"), "or", "note"],
                    ([k, s.grasp, names[s.grasp], f"{s.start_s:.2f}", f"{s.end_s:.2f}",
                      f"{s.confidence:.2f}",
                      ", ".join(f"{a.grasp} ({a.score:.2f})" for a in s.alternatives[:3]),
                      "ruled out for the object" if s.ruled_out else ""]
                     for k, s in enumerate(result.segments, start=1)))
    if result.rests:
        typer.echo("open hand: " + ", ".join(f"{r.start_s:.2f}-{r.end_s:.2f} s"
                                             for r in result.rests))
    used = result.joints
    typer.echo(f"joints: {len(used.used)} used; missing: {', '.join(used.missing) or '-'}; "
               f"not used: {', '.join(used.ignored) or '-'}")
    typer.echo(f"stream id: {result.stream_id}")


def recognise(
    file: StreamFile,
    object: Annotated[str | None, typer.Option("--object", metavar="OBJECT",
                                               help="Object id, e.g. ball.")] = None,
    subject: Annotated[str | None, typer.Option(
        "--subject", metavar="SUBJECT",
        help="Use this subject's calibrated postures, if any.")] = None,
    mapping: MappingOption = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Propose the grasp sequence of a glove recording.

    Nothing is stored: `inhand demo add` records the sequence once checked."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, snapshot=True) as session:
        raw, glove_mapping = _inputs(file, mapping)
        snapshot = cache.current()
        result = recognition.recognise_stream(session=session, snapshot=snapshot, raw=raw,
                                              mapping=glove_mapping, object_id=object,
                                              subject=subject, where="query")
    if as_json:
        print_json(result)
        return
    _print_recognition(result, {g.id: g.name for g in snapshot.catalog.grasps})


def calibrate(
    file: StreamFile,
    subject: Annotated[str, typer.Option("--subject", metavar="SUBJECT", help="Subject id.")],
    grasps: Annotated[str, typer.Option(
        "--grasps", metavar="GRASPS",
        help="The distinct grasps held, in the order held, joined by ',' e.g. 24,14,27.")],
    mapping: MappingOption = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Store a subject's postures from a recording of named grasps."""
    url, _ = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        held = recognition.parse_grasps(grasps, ("grasps",))
        raw, glove_mapping = _inputs(file, mapping)
        result = recognition.calibrate(session=session, raw=raw, mapping=glove_mapping,
                                       subject=subject, grasps=held, where="query")
    if as_json:
        print_json(result)
        return
    typer.echo(f"subject {result.subject}: {len(result.postures)} grasp(s) calibrated")
    print_table([right("grasp"), right("from s"), right("to s"), right("frames")],
                ([p.grasp, f"{p.start_s:.2f}", f"{p.end_s:.2f}", p.frames]
                 for p in result.postures))

