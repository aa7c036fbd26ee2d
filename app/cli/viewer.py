"""`inhand viewer urdf|thumbnails`: the 3D view's hand model and PNG pictures of its postures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import command_group
from app.viewer.hand_model import URDF_PATH, write_urdf
from app.viewer.postures import default_objects
from app.viewer.thumbnails import render_all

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


