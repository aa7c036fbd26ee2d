"""Success probabilities inferred from the demonstrations (paper V, `model.inference`).

One object's matrix of inferred p beside the expert's, with their 95 % intervals and the cells where
the demonstrations disagree with the expert's class (the Expert page).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, Field

from app.model.inference import DEFAULT_EXPERT_DOUBT, DEFAULT_INFERENCE_PRIOR_STRENGTH
from app.services.lab.state import LabSnapshot


class InferredMatrixPublic(BaseModel):
    """One object's inferred p, rows `from` x columns `to`, with the expert's p and a 95 % interval.

    In the order of `grasps` (None on the diagonal: a hold), whether it is inferred (else fixed at
    0: impossible and never demonstrated) and whether the demonstrations disagree with the expert
    (the expert's p outside the interval).
    """

    object: str
    grasps: list[int]
    demonstrations: int = Field(description="recorded transitions of the object behind it")
    prior_strength: float = Field(description="imaginary trials behind each expert class")
    expert_doubt: float = Field(description="prior chance that a class is wrong")
    p: list[list[float | None]]
    p_expert: list[list[float | None]]
    p_low: list[list[float | None]]
    p_high: list[list[float | None]]
    inferred: list[list[bool]]
    disagrees: list[list[bool]]


def inferred_matrix(snapshot: LabSnapshot, *, object_id: str) -> InferredMatrixPublic:
    """Given an object, return its inferred p with intervals and disagreements."""
    catalog = snapshot.catalog
    m = catalog.index_of_object(object_id, ("query", "object"))
    inference = snapshot.success_inference()
    low, high = inference.interval()
    expert = snapshot.model.success[m]
    disagrees = inference.disagrees(snapshot.model.success)[m]
    n = len(catalog.grasps)

    def grid(values: np.ndarray) -> list[list[float | None]]:
        return [[None if i == j else float(values[i, j]) for j in range(n)] for i in range(n)]

    return InferredMatrixPublic(
        object=object_id, grasps=[g.id for g in catalog.grasps],
        demonstrations=int(snapshot.model.counts[m].sum()),
        prior_strength=DEFAULT_INFERENCE_PRIOR_STRENGTH, expert_doubt=DEFAULT_EXPERT_DOUBT,
        p=grid(inference.p[m]), p_expert=grid(expert), p_low=grid(low[m]),
        p_high=grid(high[m]), inferred=inference.free[m].tolist(),
        disagrees=disagrees.tolist())
