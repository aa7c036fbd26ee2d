"""Render PNG thumbnails of the grasp postures without a browser.

The hand's URDF primitives (and optionally an object's) are turned into low-resolution
triangle meshes, posed by yourdfpy's forward kinematics in the palm frame, Lambert-shaded and
drawn with matplotlib's Agg backend (painter's algorithm over one depth-sorted collection).
`inhand viewer thumbnails OUTDIR` writes one per grasp; `inhand viewer contact-sheet PNG` one
sheet of every allowed (object, grasp) pair in its fitted posture.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import trimesh
import yourdfpy
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from app.viewer.placement import PALM_FRAME, Pose, grasp_object_pose, load_hand
from app.viewer.postures import GRASP_IDS, Primitive, grasp_posture, hand_object, holding_joints

# A view of the palmar side from the thumb side, slightly from above (palm frame: z = fingers).
VIEW_ELEVATION, VIEW_AZIMUTH = 15.0, -35.0
VIEW_CENTRE = np.array([0.0, -0.03, 0.1])
VIEW_HALF_WIDTH = 0.08
VIEW_ZOOM = 1.35
LIGHT = np.array([-0.3, -0.8, 0.6]) / np.linalg.norm([-0.3, -0.8, 0.6])

Triangles = NDArray[np.float64]  # (F, 3, 3) vertices
Colors = NDArray[np.float64]  # (F, 3) RGB in [0, 1]


def _primitive_mesh(
    shape: str,
    *,
    radius: float = 0.0,
    length: float = 0.0,
    size: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> trimesh.Trimesh:
    """Given a primitive's shape and size, return a coarse triangle mesh centred at 0."""
    if shape == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=radius)
    if shape == "cylinder":
        return trimesh.creation.cylinder(radius=radius, height=length, sections=16)
    return trimesh.creation.box(extents=size)


def hand_triangles(urdf: yourdfpy.URDF, joints: Mapping[str, float]) -> tuple[Triangles, Colors]:
    """Given a configuration, return the hand's triangles in the palm frame and their colours."""
    urdf.update_cfg(dict(joints))
    palette = {m.name: m.color.rgba[:3] for m in urdf.robot.materials if m.color is not None}
    triangles, colors = [], []
    for link in urdf.robot.links:
        link_pose = urdf.get_transform(link.name, PALM_FRAME)
        for visual in link.visuals:
            geometry = visual.geometry
            if geometry.box is not None:
                mesh = _primitive_mesh("box", size=tuple(geometry.box.size))
            elif geometry.sphere is not None:
                mesh = _primitive_mesh("sphere", radius=geometry.sphere.radius)
            else:
                mesh = _primitive_mesh(
                    "cylinder", radius=geometry.cylinder.radius, length=geometry.cylinder.length
                )
            origin = visual.origin if visual.origin is not None else np.eye(4)
            mesh.apply_transform(link_pose @ origin)
            triangles.append(mesh.triangles)
            colors.append(np.tile(palette[visual.material.name], (len(mesh.faces), 1)))
    return np.concatenate(triangles), np.concatenate(colors)


def object_triangles(parts: tuple[Primitive, ...], pose: Pose) -> tuple[Triangles, Colors]:
    """Given object primitives and their pose in the palm frame, return triangles and colours."""
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = pose.rotation, pose.position
    triangles, colors = [], []
    for part in parts:
        mesh = _primitive_mesh(part.shape, radius=part.radius, length=part.length, size=part.size)
        mesh.apply_translation(part.offset)
        mesh.apply_transform(transform)
        triangles.append(mesh.triangles)
        colors.append(np.tile(np.array(part.color) / 255.0, (len(mesh.faces), 1)))
    return np.concatenate(triangles), np.concatenate(colors)


def _shade(triangles: Triangles, colors: Colors) -> Colors:
    """Given triangles and base colours, return two-sided Lambert-shaded colours."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    diffuse = np.abs(normals @ LIGHT)
    return np.clip(colors * (0.45 + 0.6 * diffuse)[:, None], 0.0, 1.0)


def render_thumbnail(
    urdf: yourdfpy.URDF,
    grasp_id: int,
    path: Path,
    *,
    size: int = 256,
    object_id: str | None = None,
) -> Path:
    """Given a grasp id, write its PNG thumbnail to path.

    The picture shows the hand, and the object if given, in the pair's fitted posture."""
    triangles, colors = hand_triangles(urdf, holding_joints(grasp_id, object_id))
    if object_id is not None:
        pose = grasp_object_pose(urdf, grasp_id, object_id)
        extra = object_triangles(hand_object(object_id).parts, pose)
        triangles = np.concatenate([triangles, extra[0]])
        colors = np.concatenate([colors, extra[1]])
    figure = Figure(figsize=(size / 100, size / 100), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d")
    axes.add_collection3d(
        Poly3DCollection(triangles, facecolors=_shade(triangles, colors), edgecolors="none")
    )
    for setter, centre in zip(
        (axes.set_xlim, axes.set_ylim, axes.set_zlim), VIEW_CENTRE, strict=True
    ):
        setter(centre - VIEW_HALF_WIDTH, centre + VIEW_HALF_WIDTH)
    axes.set_box_aspect((1.0, 1.0, 1.0), zoom=VIEW_ZOOM)
    axes.view_init(elev=VIEW_ELEVATION, azim=VIEW_AZIMUTH)
    axes.set_axis_off()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, facecolor="white")
    return path


def render_all(
    outdir: Path, *, size: int = 256, object_id: str | None = None, held: bool = False
) -> list[Path]:
    """Given a directory, write grasp_01.png .. grasp_33.png there and return their paths.

    Each grasp holds `object_id` if given, or with `held` the object its posture is shaped
    around (postures.toml `holds`), or nothing.
    """
    if held and object_id is not None:
        raise ValueError("give an object or held, not both")
    urdf = load_hand()
    return [
        render_thumbnail(
            urdf,
            grasp_id,
            outdir / f"grasp_{grasp_id:02d}.png",
            size=size,
            object_id=grasp_posture(grasp_id).holds if held else object_id,
        )
        for grasp_id in GRASP_IDS
    ]


def render_contact_sheet(
    path: Path, pairs: Sequence[tuple[str, int]], *, tile: int = 160, columns: int = 10,
    labels: Mapping[tuple[str, int], str] | None = None,
) -> Path:
    """Given (object id, grasp id) pairs, write their held pictures in one PNG grid.

    Each picture is labelled "object-grasp" (and the label given for it); the PNG's path is
    returned."""
    urdf = load_hand()
    rows = -(-len(pairs) // columns)
    caption = 14
    sheet = Image.new("RGB", (columns * tile, rows * (tile + caption)), "white")
    draw = ImageDraw.Draw(sheet)
    with tempfile.TemporaryDirectory() as scratch:
        for index, (object_id, grasp_id) in enumerate(pairs):
            picture = render_thumbnail(urdf, grasp_id, Path(scratch) / "tile.png", size=tile,
                                       object_id=object_id)
            left, top = (index % columns) * tile, (index // columns) * (tile + caption)
            with Image.open(picture) as image:
                sheet.paste(image.convert("RGB"), (left, top + caption))
            text = f"{object_id}-{grasp_id}"
            if labels and (object_id, grasp_id) in labels:
                text += f" {labels[object_id, grasp_id]}"
            draw.text((left + 3, top + 1), text, fill="black")
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.quantize(colors=256).save(path, optimize=True)  # a palette: a third of the bytes
    return path
