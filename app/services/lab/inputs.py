"""What a lab's model is built from (II-A, III-A).

The expert's p per object from the class of each transition and the class probabilities, the grasps
each object allows, D, h_i and the counts. One builder for the lab's database, the seed files
(simulations) and the benchmarks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.db.repository import Hyperparameters
from app.model.lab import LabModel, build_lab_model
from app.model.taxonomy import Grasp, GraspObject
from app.seed import SeedData, load_seed


@dataclass(frozen=True, slots=True)
class ModelInputs:
    """The arguments of `build_lab_model`.

    Expert p (N, N) or (M, N, N), feasible (M, N), the horizon D, h_i (a number or (M, N, N))
    and the counts (M, N, N, N), if any.
    """

    transition_p: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    horizon: int
    prior_strength: float | NDArray[np.float64]
    counts: NDArray[np.int64] | None = None

    def build(self) -> LabModel:
        """The model (eqs. 4-17)."""
        return build_lab_model(transition_p=self.transition_p, feasible=self.feasible,
                               horizon=self.horizon, prior_strength=self.prior_strength,
                               counts=self.counts)


def model_inputs(
    *,
    grasps: Sequence[Grasp],
    objects: Sequence[GraspObject],
    class_codes: NDArray[np.integer],
    hyperparameters: Hyperparameters,
    prior_strength: NDArray[np.float64] | None = None,
    counts: NDArray[np.int64] | None = None,
) -> ModelInputs:
    """The model's inputs from the grasps, objects, transition classes and hyperparameters.

    Given the grasps and objects in array order, the taxonomy.CLASS_CODES (N, N) or (M, N, N) of
    every transition (`transition_rules.ObjectClasses.codes`) and the hyperparameters; h_i is the
    default prior strength unless given per parent set.
    """
    feasible = np.array([[g.id not in o.infeasible_grasps for g in grasps] for o in objects],
                        dtype=bool).reshape(len(objects), len(grasps))
    return ModelInputs(
        transition_p=hyperparameters.class_probabilities()[class_codes],
        feasible=feasible,
        horizon=hyperparameters.horizon,
        prior_strength=(hyperparameters.prior_strength if prior_strength is None
                        else prior_strength),
        counts=counts,
    )


def seed_inputs(seed: SeedData | None = None) -> ModelInputs:
    """The seed lab (seed_data/) with the paper's hyperparameters and no counts."""
    seed = seed or load_seed()
    return model_inputs(grasps=seed.grasps, objects=seed.objects,
                        class_codes=seed.object_classes.codes,
                        hyperparameters=Hyperparameters.paper_defaults())
