"""When to stop recording: the plan changes still on offer, per object (paper V, issue 15).

The measure is the expected number of the object's generated plans whose choice flips after one
more recording of a query (`strategies.plan_change_values`: a flip at a parent set is another
move overtaking the plan's, `strategies.flip_probabilities`). The advice names the lab
strategy's best next query and next batch, as the Record queue would lease them, so that the
Progress page and the queue agree, with their expected plan changes; recording is worth stopping
when even the query offering the most is expected to change fewer plans than the threshold.

Once a parent set's two leading moves are more than one pseudo-count apart, one recording cannot
swap them: the measure falls to 0 as the sets the plans pass through are recorded, except where
the humans' own choice is an even split (those plans stay a coin toss, and cheap to get wrong).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.model.lab import LabModel
from app.model.strategies import (
    PAPER_BATCH,
    object_belief,
    plan_change_values,
    queue_strategy,
)

#: Expected plan changes of the most promising next recording below which recording should stop.
DEFAULT_STOP_THRESHOLD = 0.05


@dataclass(frozen=True, slots=True)
class StoppingAdvice:
    """For one object: the strategy's best next query and next batch, their expected plan
    changes, the most any query offers, and whether to stop (that is below the threshold, or
    nothing is left to ask)."""

    object_index: int
    strategy: str
    best_query: tuple[int, int] | None
    best_plan_changes: float
    batch: tuple[tuple[int, int], ...]
    batch_plan_changes: float
    most_plan_changes: float
    threshold: float
    stop: bool


def stopping_advice(
    model: LabModel,
    object_index: int,
    *,
    strategy_name: str,
    batch: int = PAPER_BATCH,
    threshold: float = DEFAULT_STOP_THRESHOLD,
) -> StoppingAdvice:
    """Return the best next query and batch of one object by the lab's strategy
    (`queue_strategy`) and the expected plan changes they and the best query bring."""
    if threshold < 0:
        raise ValueError("stop threshold must be >= 0")
    chosen = [(s, g) for _, s, g in queue_strategy(strategy_name, batch).select(
        model, np.random.default_rng(0), objects=[object_index])]
    belief = object_belief(model, object_index)
    changes = np.where(belief.decided, plan_change_values(belief), 0.0)
    chosen_changes = [float(changes[state, goal]) for state, goal in chosen]
    most = float(changes.max(initial=0.0))
    return StoppingAdvice(
        object_index=object_index,
        strategy=strategy_name,
        best_query=chosen[0] if chosen else None,
        best_plan_changes=chosen_changes[0] if chosen else 0.0,
        batch=tuple(chosen),
        batch_plan_changes=float(sum(chosen_changes)),
        most_plan_changes=most,
        threshold=threshold,
        stop=not chosen or most < threshold,
    )
