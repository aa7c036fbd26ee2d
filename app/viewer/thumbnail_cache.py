"""Grasp thumbnails rendered once, on first request, into a cache directory.

Files live under a directory named after a digest of the hand model, the postures and the
object primitives, so editing any of them renders fresh images instead of serving stale ones.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import threading
from pathlib import Path

import yourdfpy

from app.viewer.hand_model import URDF_PATH
from app.viewer.placement import load_hand
from app.viewer.postures import HELD_POSTURES_PATH, OBJECTS_PATH, POSTURES_PATH
from app.viewer.thumbnails import render_thumbnail

THUMBNAIL_SIZE = 192  # pixels; the palette shows them at about a third of that


def model_digest(
    paths: tuple[Path, ...] = (URDF_PATH, POSTURES_PATH, OBJECTS_PATH, HELD_POSTURES_PATH),
) -> str:
    """Given the files the pictures are made from, return a short digest of their contents."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


class ThumbnailCache:
    """PNG thumbnails of each grasp, alone or holding an object, rendered on demand."""

    def __init__(self, directory: Path, *, size: int = THUMBNAIL_SIZE) -> None:
        self.directory = directory / f"{model_digest()}-{size}"
        self._size = size
        self._lock = threading.Lock()  # one yourdfpy model, not thread-safe
        self._urdf: yourdfpy.URDF | None = None

    def path(self, grasp_id: int, object_id: str | None = None) -> Path:
        """Given a grasp id (and an object id), return its PNG, rendering it the first time."""
        name = f"grasp_{grasp_id:02d}{'_' + object_id if object_id else ''}.png"
        target = self.directory / name
        if target.exists():
            return target
        with self._lock:
            if target.exists():
                return target
            if self._urdf is None:
                self._urdf = load_hand()
            self.directory.mkdir(parents=True, exist_ok=True)
            # Render beside the target and rename, so a reader never sees half a file.
            handle, scratch = tempfile.mkstemp(suffix=".png", dir=self.directory)
            os.close(handle)
            try:
                render_thumbnail(self._urdf, grasp_id, Path(scratch), size=self._size,
                                 object_id=object_id)
                os.replace(scratch, target)
            finally:
                Path(scratch).unlink(missing_ok=True)
        return target
