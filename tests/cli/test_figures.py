"""`inhand figure entropy|graph`: PNG files of the Progress page's figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from app.cli import app
from tests.cli.runner import runner


def _pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def test_entropy_and_graph_figures_are_written(database_url: str, tmp_path: Path) -> None:
    entropy, graph = tmp_path / "out" / "entropy.png", tmp_path / "graph.png"
    done = runner.invoke(app, ["figure", "entropy", "--object", "ball", "-o", str(entropy),
                               "--bins", "10", "--database-url", database_url])
    assert done.exit_code == 0, done.output
    assert f"wrote {entropy}" in done.output
    done = runner.invoke(app, ["figure", "graph", "--object", "ball", "-o", str(graph),
                               "--database-url", database_url])
    assert done.exit_code == 0, done.output
    for path in (entropy, graph):
        pixels = _pixels(path)
        assert pixels.shape[0] > 500 and pixels.std() > 10


def test_the_object_independent_graph_needs_no_object(database_url: str, tmp_path: Path) -> None:
    done = runner.invoke(app, ["figure", "graph", "-o", str(tmp_path / "fig6.png"),
                               "--database-url", database_url])
    assert done.exit_code == 0, done.output
    assert (tmp_path / "fig6.png").stat().st_size > 10_000


def test_an_unknown_object_is_a_user_error(database_url: str, tmp_path: Path) -> None:
    done = runner.invoke(app, ["figure", "entropy", "--object", "spoon", "-o",
                               str(tmp_path / "x.png"), "--database-url", database_url])
    assert done.exit_code == 2
    assert "unknown object 'spoon'" in done.output
    assert not (tmp_path / "x.png").exists()
