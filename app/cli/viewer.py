"""The `inhand viewer` commands: the 3D view's hand model, fitted postures and pictures.

`urdf`, `thumbnails`, `fit` and `contact-sheet` write the hand model, the postures fitted to each
allowed (object, grasp) pair, and PNG pictures of them."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import command_group
from app.seed import load_seed
from app.viewer.fitting import Fitter, allowed_pairs, held_object, held_postures_text
from app.viewer.hand_model import URDF_PATH, write_urdf
from app.viewer.holding import default_hand_shapes
from app.viewer.placement import load_hand
from app.viewer.postures import (
    HELD_POSTURES_PATH,
    default_objects,
    grasp_posture,
    held_posture,
    open_posture,
)
from app.viewer.thumbnails import render_all, render_contact_sheet

viewer_app = command_group("The 3D view's hand model and grasp pictures.")


@viewer_app.command("urdf")
def urdf(
    output: Annotated[Path, typer.Option("--output", "-o", metavar="FILE",
                                         help="URDF file to write")] = URDF_PATH,
) -> None:
    """Write the hand's URDF from its dimension table.

    By default over the file the viewer loads."""
    typer.echo(f"wrote {write_urdf(output)}")


@viewer_app.command("thumbnails")
def thumbnails(
    outdir: Annotated[Path, typer.Argument(metavar="DIR",
                                           help="directory for grasp_01.png .. grasp_33.png")],
    size: Annotated[int, typer.Option(min=32, max=2048, metavar="PIXELS",
                                      help="width and height in pixels")] = 256,
    object_id: Annotated[str | None, typer.Option(
        "--object", metavar="OBJECT", help="object every grasp holds, e.g. pen",
        show_default=False)] = None,
    held: Annotated[bool, typer.Option(
        "--held", help="each grasp holds the object its posture is shaped around")] = False,
) -> None:
    """Render each grasp's posture as PNG, alone or with an object."""
    objects = sorted(default_objects())
    if object_id is not None and object_id not in objects:
        typer.echo(f"error: --object: unknown object {object_id!r}; one of {', '.join(objects)}",
                   err=True)
        raise typer.Exit(2)
    if held and object_id is not None:
        typer.echo("error: --object and --held: give one of them, not both", err=True)
        raise typer.Exit(2)
    for path in render_all(outdir, size=size, object_id=object_id, held=held):
        typer.echo(str(path))


@viewer_app.command("fit")
def fit(
    output: Annotated[Path, typer.Option(
        "--output", "-o", metavar="FILE", help="TOML file to write")] = HELD_POSTURES_PATH,
    only: Annotated[list[str] | None, typer.Option(
        "--only", metavar="OBJECT[-GRASP]",
        help="refit only these objects or pairs (e.g. bottle, pen-17); the others keep their "
             "stored posture, checked anew", show_default=False)] = None,
) -> None:
    """Fit a posture to each allowed (object, grasp) pair."""
    lab = load_seed()
    grasps = {grasp.id: grasp for grasp in lab.grasps}
    fitter = Fitter(load_hand(), default_hand_shapes(), open_posture())
    fits = []
    started = time.perf_counter()
    objects = {obj.id: obj for obj in lab.objects}
    pairs = allowed_pairs(lab.objects, lab.grasps)
    names = {f"{object_id}-{grasp_id}" for object_id, grasp_id in pairs} | set(objects)
    unknown = sorted(set(only or ()) - names)
    if unknown:
        typer.echo(f"error: --only: {', '.join(unknown)} is no object or allowed pair", err=True)
        raise typer.Exit(2)
    for object_id, grasp_id in pairs:
        obj = held_object(objects[object_id], grasp_id)
        stored = held_posture(grasp_id, object_id)
        if only and stored is not None and not {object_id, f"{object_id}-{grasp_id}"} & set(only):
            fitted = fitter.stored(grasps[grasp_id], obj, stored)
        else:
            fitted = fitter.fit(grasps[grasp_id], grasp_posture(grasp_id), obj)
        fits.append((object_id, grasp_id, fitted))
        verdict = "holds" if fitted.check.passed else "; ".join(fitted.check.failures)
        typer.echo(f"{object_id}-{grasp_id}: {verdict}")
    passing = sum(fitted.check.passed for *_, fitted in fits)
    output.write_text(held_postures_text(fits), encoding="utf-8")
    typer.echo(f"wrote {output}: {passing} of {len(fits)} pairs hold their object "
               f"({time.perf_counter() - started:.0f} s)")


@viewer_app.command("contact-sheet")
def contact_sheet(
    output: Annotated[Path, typer.Argument(metavar="FILE",
                                           help="PNG to write, e.g. docs/postures.png")],
    tile: Annotated[int, typer.Option(min=64, max=512, metavar="PIXELS",
                                      help="pixels per picture")] = 160,
) -> None:
    """Draw each allowed pair in its fitted posture on one PNG."""
    lab = load_seed()
    grasps = {grasp.id: grasp.name for grasp in lab.grasps}
    pairs = allowed_pairs(lab.objects, lab.grasps)
    labels = {pair: grasps[pair[1]] for pair in pairs}
    typer.echo(f"wrote {render_contact_sheet(output, pairs, tile=tile, labels=labels)}")
