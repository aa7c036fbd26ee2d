"""Hypothesis strategies for small random grasp-transition models."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from app.model.mdp import success_tensor

#: Probabilities drawn from the expert's classes plus arbitrary values, so ties and zeros occur.
_PROBABILITIES = st.sampled_from([0.0, 0.0, 0.2, 0.8, 1.0]) | st.floats(0.0, 1.0, width=32)


@st.composite
def success_tensors(draw: st.DrawFn, max_objects: int = 2, max_grasps: int = 5) -> np.ndarray:
    """A random P (M, N, N) built by `success_tensor` from random p and feasibility."""
    n_objects = draw(st.integers(1, max_objects))
    n_grasps = draw(st.integers(2, max_grasps))
    p = draw(arrays(np.float64, (n_objects, n_grasps, n_grasps), elements=_PROBABILITIES))
    feasible = draw(arrays(np.bool_, (n_objects, n_grasps), elements=st.booleans() | st.just(True)))
    return success_tensor(p, feasible)


@st.composite
def count_tensors(draw: st.DrawFn, shape: tuple[int, ...]) -> np.ndarray:
    """Random small observation counts N (M, N, N, N), mostly zero, none on holds (j == i)."""
    counts = draw(arrays(np.int64, shape, elements=st.sampled_from([0, 0, 0, 0, 1, 2, 5])))
    n_grasps = shape[1]
    counts[:, np.arange(n_grasps), :, np.arange(n_grasps)] = 0
    return counts
