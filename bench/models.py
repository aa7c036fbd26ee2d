"""The models the benchmarks run on: the seed lab and synthetic labs of any size.

Synthetic labs copy the seed's density: each ordered pair of grasps is easy (p = 0.8), complex
(0.2) or impossible (0) with the seed's class frequencies, and each object rules out a share of
the grasps drawn from the seed's range, so that the dynamic programme, the chain enumeration and
the graph searches see the same kind of graph at every size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.mdp import DEFAULT_HORIZON

#: Share of ordered grasp pairs per success probability in the seed's transition table
#: (seed_data/, III-A.1: easy 0.8, complex 0.2, impossible 0), and the range of the share of
#: grasps each seed object allows.
_SEED_CLASS_SHARE = {0.8: 0.26, 0.2: 0.31, 0.0: 0.43}
_SEED_FEASIBLE_SHARE = (0.30, 0.64)


@dataclass(frozen=True, slots=True)
class LabInput:
    """What `build_lab_model` takes: expert p (N, N), feasibility (M, N) and the horizon."""

    name: str
    transition_p: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    horizon: int = DEFAULT_HORIZON

    @property
    def n_objects(self) -> int:
        return int(self.feasible.shape[0])

    @property
    def n_grasps(self) -> int:
        return int(self.feasible.shape[1])


def seed_lab() -> LabInput | None:
    """The reviewed seed lab (33 Feix grasps, the paper's 9 objects) as the lab builds it, or
    None if app.seed or its data are not there."""
    try:
        from app.services.lab.inputs import seed_inputs
    except ImportError:
        return None
    inputs = seed_inputs()
    n_objects, n_grasps = inputs.feasible.shape
    return LabInput(name=f"seed (N={n_grasps}, M={n_objects})",
                    transition_p=inputs.transition_p, feasible=inputs.feasible,
                    horizon=inputs.horizon)


def synthetic_lab(n_grasps: int, n_objects: int, seed: int = 0) -> LabInput:
    """A random lab of the seed's density with N grasps and M objects."""
    rng = np.random.default_rng([seed, n_grasps, n_objects])
    values = np.array(list(_SEED_CLASS_SHARE))
    shares = np.array(list(_SEED_CLASS_SHARE.values()))
    p = rng.choice(values, size=(n_grasps, n_grasps), p=shares / shares.sum())
    np.fill_diagonal(p, 0.0)
    low, high = _SEED_FEASIBLE_SHARE
    share = rng.uniform(low, high, size=(n_objects, 1))
    feasible = rng.random((n_objects, n_grasps)) < share
    return LabInput(name=f"synthetic (N={n_grasps}, M={n_objects})", transition_p=p,
                    feasible=feasible)


def benchmark_lab() -> LabInput:
    """The seed lab when it loads, else a synthetic one of its size (N = 33, M = 9)."""
    lab = seed_lab()
    return lab if lab is not None else synthetic_lab(33, 9)
