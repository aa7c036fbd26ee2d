"""`inhand viewer urdf|thumbnails`: the 3D view's hand model and PNG pictures of its postures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from app.viewer.hand_model import URDF_PATH, write_urdf
from app.viewer.postures import default_objects
from app.viewer.thumbnails import render_all

viewer_app = typer.Typer(help="The 3D view's hand model and grasp pictures.", no_args_is_help=True)


@viewer_app.command("urdf")
def urdf(
    output: Annotated[Path, typer.Option("--output", "-o", help="URDF file to write")] = URDF_PATH,
) -> None:
    """Write the hand's URDF from its dimension table (default: the one the viewer loads)."""
    typer.echo(f"wrote {write_urdf(output)}")


@viewer_app.command("thumbnails")
def thumbnails(
    outdir: Annotated[Path, typer.Argument(help="directory for grasp_01.png .. grasp_33.png")],
    size: Annotated[int, typer.Option(min=32, max=2048, help="width and height in pixels")] = 256,
    object_id: Annotated[str | None, typer.Option(
        "--object", help="object every grasp holds, e.g. pen", show_default=False)] = None,
    held: Annotated[bool, typer.Option(
        "--held", help="each grasp holds the object its posture is shaped around")] = False,
) -> None:
    """Render a PNG of each grasp's posture, alone or holding an object."""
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


def register(app: typer.Typer) -> None:
    """Add `viewer urdf` and `viewer thumbnails` to the CLI."""
    app.add_typer(viewer_app, name="viewer")
