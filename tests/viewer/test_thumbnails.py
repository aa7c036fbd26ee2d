from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from app.viewer.placement import load_hand
from app.viewer.thumbnails import render_all, render_thumbnail


def _pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def test_thumbnails_are_non_blank_pngs(tmp_path: Path) -> None:
    urdf = load_hand()
    large = render_thumbnail(urdf, 1, tmp_path / "g01.png", size=128)
    pinch = render_thumbnail(urdf, 24, tmp_path / "g24.png", size=128, object_id="pen")
    a, b = _pixels(large), _pixels(pinch)
    assert a.shape == (128, 128, 3)
    assert a.std() > 20 and b.std() > 20
    assert (a.sum(axis=2) < 600).mean() > 0.1  # a fair share of the image is not background
    assert np.abs(a - b).mean() > 5  # different grasps look different


def test_render_all_writes_one_png_per_grasp(tmp_path: Path) -> None:
    paths = render_all(tmp_path / "thumbs", size=48)
    assert [path.name for path in paths] == [f"grasp_{g:02d}.png" for g in range(1, 34)]
    assert all(_pixels(path).std() > 10 for path in paths)
