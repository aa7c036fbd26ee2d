"""`inhand viewer urdf|thumbnails|fit|contact-sheet`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from app.viewer.hand_model import hand_urdf
from tests.cli.runner import run


def test_urdf_writes_the_generated_model(tmp_path: Path) -> None:
    output = tmp_path / "hand" / "hand.urdf"
    done = run("viewer", "urdf", "--output", str(output))
    assert done.exit_code == 0, done.output
    assert done.output.strip() == f"wrote {output}"
    assert output.read_text(encoding="utf-8") == hand_urdf()


def test_thumbnails_of_each_grasp_with_its_held_object(tmp_path: Path) -> None:
    done = run("viewer", "thumbnails", str(tmp_path), "--size", "40", "--held")
    assert done.exit_code == 0, done.output
    names = [Path(line).name for line in done.output.split()]
    assert names == [f"grasp_{g:02d}.png" for g in range(1, 34)]
    with Image.open(tmp_path / "grasp_11.png") as image:
        pixels = np.asarray(image.convert("RGB"), dtype=float)
    assert pixels.shape == (40, 40, 3)
    ball_yellow = (pixels[..., 0] > 150) & (pixels[..., 1] > 150) & (pixels[..., 2] < 100)
    assert ball_yellow.sum() > 20  # 11 Power Sphere holds the (yellow) ball


def test_thumbnails_refuse_bad_options_and_write_nothing(tmp_path: Path) -> None:
    done = run("viewer", "thumbnails", str(tmp_path / "a"), "--object", "teapot")
    assert done.exit_code == 2
    assert "--object: unknown object 'teapot'; one of ball, book" in done.output
    done = run("viewer", "thumbnails", str(tmp_path / "b"), "--object", "pen", "--held")
    assert done.exit_code == 2 and "not both" in done.output
    done = run("viewer", "thumbnails", str(tmp_path / "c"), "--size", "4")
    assert done.exit_code == 2 and "--size" in done.output
    assert not any(tmp_path.iterdir())


def test_contact_sheet_draws_every_allowed_pair(tmp_path: Path) -> None:
    output = tmp_path / "docs" / "postures.png"
    done = run("viewer", "contact-sheet", str(output), "--tile", "64")
    assert done.exit_code == 0, done.output
    assert done.output.strip() == f"wrote {output}"
    with Image.open(output) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=float)
    # 102 pairs in rows of 10: 11 rows of a 14-pixel caption over a 64-pixel picture.
    assert pixels.shape == (11 * (64 + 14), 10 * 64, 3)
    first = pixels[14:78, :64]  # key-8, Prismatic 2 Finger: the hand and the gold key
    assert first.std() > 20
    last_row_blank = pixels[10 * 78 + 14:, 2 * 64:]  # the eleventh row has two pictures
    assert last_row_blank.min() == 255


def test_fit_refuses_an_unknown_object_or_pair_and_writes_nothing(tmp_path: Path) -> None:
    output = tmp_path / "held.toml"
    for name in ("teapot", "ball-24"):  # 24 Tip Pinch is impossible on the ball
        done = run("viewer", "fit", "--only", name, "--output", str(output))
        assert done.exit_code == 2
        assert f"--only: {name} is no object or allowed pair" in done.output
    assert not output.exists()
