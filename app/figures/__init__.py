"""PNG figures drawn with matplotlib's object API (no pyplot state, safe in any thread).

The Progress page's figures (paper Figs. 6 and 8) and the experiments' (learning curves, the ball
experiment's Figs. 8 and 9).
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def save_png(figure: Figure, path: Path, dpi: int = 150) -> None:
    """Write the figure to `path` as PNG, making its directory if needed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=dpi)
