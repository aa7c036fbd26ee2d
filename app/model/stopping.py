"""When to stop recording: the expected information gain still on offer, per object (paper V).

The gain of a query is the expected KL reduction (Tong & Koller, `strategies.expected_kl_reduction`)
summed over the parent sets its recording is expected to pass through (`strategies.query_gains`),
in nats. The next batch is the `batch` best distinct queries; its gain is the sum of theirs (first
order: queries of different parent sets barely change each other's gains). Recording is worth
stopping when even the best next query is expected to bring less than the threshold.

A parent set with K plausible moves and h_i + N_i (pseudo-)observations gains about
(K - 1) / (2 (h_i + N_i)^2): with h_i = 30 a fresh even two-move set offers 5.2e-4 nats, and
falls below the default threshold of 1e-4 after 40 recorded visits (h_i + N_i = 70).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.model.lab import LabModel
from app.model.strategies import PAPER_BATCH, query_gains, top_queries

#: Expected gain (nats) of the best next recording below which recording should stop.
DEFAULT_STOP_THRESHOLD = 1e-4


@dataclass(frozen=True, slots=True)
class StoppingAdvice:
    """For one object: the best next query and the next batch, their expected gains (nats),
    and whether to stop (best gain below the threshold, or nothing left to ask)."""

    object_index: int
    best_query: tuple[int, int] | None
    best_gain: float
    batch: tuple[tuple[int, int], ...]
    batch_gain: float
    threshold: float
    stop: bool


def stopping_advice(
    model: LabModel,
    object_index: int,
    *,
    batch: int = PAPER_BATCH,
    threshold: float = DEFAULT_STOP_THRESHOLD,
) -> StoppingAdvice:
    """Return the expected gain of the best next query and of the next `batch` of one object."""
    if threshold < 0:
        raise ValueError("stop threshold must be >= 0")
    gains = query_gains(model, object_index)
    scores = np.where(model.object_policy("learned", object_index).decided, gains, -np.inf)
    chosen = top_queries(scores, batch)
    chosen_gains = [float(gains[state, goal]) for state, goal in chosen]
    best_gain = chosen_gains[0] if chosen else 0.0
    return StoppingAdvice(
        object_index=object_index,
        best_query=chosen[0] if chosen else None,
        best_gain=best_gain,
        batch=tuple(chosen),
        batch_gain=float(sum(chosen_gains)),
        threshold=threshold,
        stop=best_gain < threshold,
    )
