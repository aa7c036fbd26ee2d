"""When to stop recording: whether recordings still make the plans right, per object (paper V).

The rule. Recording an object is worth stopping once its last `window` recordings changed
fewer than a fraction `most_changed` of its generated plans (the policy order's plan of every
decided (start, goal) pair, `changed_plans`): the plans have settled. Plan agreement and regret
(`plan_measures`) can change only through plans that change, so when the plans of the last
window stood still, so does what more recordings would buy, unless they start moving again. The
rule compares the model with the same model less the object's last `window` demonstrations
(eq. 17 is a function of the counts, so that is the model as it was); an object with fewer
recordings goes on.

Beside it, the expected plan agreement A: the posterior probability that a generated plan is the
one the humans would most likely take at every step, averaged over the pairs
(`posterior_plan_agreement`): for a plan s_0 -> ... -> s_L, the product over its steps of P(the
plan's move is the largest of theta ~ Dir(alpha(s_t, goal))) (eq. 17's Dirichlet posterior;
parent sets are independent under it, and a plan never visits one twice), from AGREEMENT_DRAWS
seeded draws. It says how sure the plans are, not whether recordings still change them: it goes
on rising with the counts after the plans have settled.

The earlier measure, kept beside it (it no longer decides): the expected number of the object's
generated plans whose choice flips after one more recording of a query
(`strategies.plan_change_values`: a flip at a parent set is another move overtaking the plan's,
`scores.flip_probabilities`). The advice names the lab
strategy's best next query and next batch, as the Record queue would lease them, so that the
Progress page and the queue agree, with their expected plan changes. It stopped early: once a
parent set's two leading moves are more than one pseudo-count apart, one recording cannot swap
them, so it falls to 0 long before the leading moves are the right ones, and stopping on it cost
plan agreement (docs/stopping.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.active.scores import object_plans
from app.model.active.strategies import (
    PAPER_BATCH,
    ObjectBelief,
    object_belief,
    plan_change_values,
    queue_strategy,
)
from app.model.lab import LabModel

#: Expected plan changes of the most promising next recording below which recording should stop.
DEFAULT_STOP_THRESHOLD = 0.05

#: Recordings of an object over which the rule counts the plans that changed.
DEFAULT_STOP_WINDOW = 200

#: Fraction of the object's plans changed over the window below which recording should stop.
DEFAULT_MOST_CHANGED = 0.01

#: Posterior draws behind the expected plan agreement.
AGREEMENT_DRAWS = 256

#: Gamma variates drawn at once (8 MB of float64).
_BLOCK_ELEMENTS = 1 << 20


def leading_probabilities(
    alpha: NDArray[np.floating], moves: NDArray[np.integer], draws: int = AGREEMENT_DRAWS,
    seed: int = 0,
) -> NDArray[np.float64]:
    """P(theta[move] is the largest of theta ~ Dir(alpha)) (K,), estimated from `draws` draws.

    Given Dirichlet parameters alpha (K, N) of K parent sets and a move (K,) of each; seeded: the
    same alpha, the same answer. theta's order is that of independent Gamma(alpha_k) variates, so
    those are drawn; 0 where alpha[move] = 0.
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    moves = np.asarray(moves, dtype=np.int64)
    rng = np.random.default_rng(seed)
    found = np.zeros(len(moves))
    per_block = max(1, _BLOCK_ELEMENTS // max(1, draws * alpha.shape[1]))
    for first in range(0, len(moves), per_block):
        part = alpha[first:first + per_block]
        gammas = rng.gamma(np.broadcast_to(part, (draws, *part.shape)))
        leader = gammas.argmax(axis=2)
        found[first:first + per_block] = np.mean(leader == moves[first:first + per_block],
                                                 axis=0)
    return np.where(alpha[np.arange(len(moves)), moves] > 0, found, 0.0)


def posterior_plan_agreement(
    belief: ObjectBelief, chains: NDArray[np.integer], draws: int = AGREEMENT_DRAWS,
) -> float:
    """The expected plan agreement A (module docstring) of one object; 1 when no pair is decided.

    Given its belief (`strategies.object_belief`) and its plans (N, N, D + 1), axes goal, start,
    step (`scores.object_plans`).
    """
    starts, goals = np.nonzero(belief.decided)
    if not starts.size:
        return 1.0
    steps = np.asarray(chains)[goals, starts]
    here, there = steps[:, :-1], steps[:, 1:]
    moved = there >= 0
    pair = np.broadcast_to(np.arange(len(goals))[:, None], here.shape)[moved]
    goal = np.broadcast_to(goals[:, None], here.shape)[moved]
    state, move = here[moved], there[moved]
    sets, index = np.unique(np.stack([state, goal, move]), axis=1, return_inverse=True)
    leading = leading_probabilities(belief.alpha[sets[0], sets[1]], sets[2], draws)
    agreement = np.ones(len(goals))
    np.multiply.at(agreement, pair, leading[index.ravel()])
    # A pair without a plan, or whose chain misses its goal, never agrees.
    ends = np.take_along_axis(steps, moved.sum(axis=1, keepdims=True), axis=1)[:, 0]
    agreement[(ends != goals) | ~moved.any(axis=1)] = 0.0
    return float(agreement.mean())


def object_plan_agreement(model: LabModel, object_index: int) -> float:
    """The expected plan agreement A of one object of the model (kept with the model)."""
    return model.derived(object_index, ("plan-agreement",), lambda: posterior_plan_agreement(
        object_belief(model, object_index, plans=False), object_plans(model, object_index)))


def changed_plans(model: LabModel, earlier: LabModel, object_index: int) -> tuple[int, int]:
    """How many of an object's decided pairs have a generated plan that changed, out of how many.

    The generated plan is the policy order's (`scores.object_plans`), compared between `earlier` and
    `model`.
    """
    starts, goals = np.nonzero(model.object_policy("learned", object_index).decided)
    now = object_plans(model, object_index)[goals, starts]
    before = object_plans(earlier, object_index)[goals, starts]
    return int(np.any(now != before, axis=1).sum()), int(len(goals))


@dataclass(frozen=True, slots=True)
class StoppingAdvice:
    """For one object: the best next queries, the plans they may change, and whether to stop.

    The strategy's best next query and next batch, their expected plan changes, the most any query
    offers; the expected plan agreement; the plans changed over the last `window` recordings out of
    the decided pairs (changed None: fewer recordings) and whether to stop (changed / pairs below
    `most_changed`, or nothing is left to ask).
    """

    object_index: int
    strategy: str
    best_query: tuple[int, int] | None
    best_plan_changes: float
    batch: tuple[tuple[int, int], ...]
    batch_plan_changes: float
    most_plan_changes: float
    threshold: float
    plan_agreement: float
    changed: int | None
    pairs: int
    window: int
    most_changed: float
    stop: bool


def stopping_advice(
    model: LabModel,
    object_index: int,
    *,
    strategy_name: str,
    batch: int = PAPER_BATCH,
    threshold: float = DEFAULT_STOP_THRESHOLD,
    earlier: LabModel | None = None,
    window: int = DEFAULT_STOP_WINDOW,
    most_changed: float = DEFAULT_MOST_CHANGED,
) -> StoppingAdvice:
    """One object's best next query and batch by the lab's strategy, and the stopping measures.

    By `queue_strategy`: the expected plan changes they and the best query bring, the expected plan
    agreement, and the stopping rule's plans changed since `earlier` (the model without the object's
    last `window` demonstrations; None: it has fewer).
    """
    if threshold < 0 or not 0 <= most_changed <= 1:
        raise ValueError("stop threshold must be >= 0 and most_changed within [0, 1]")
    chosen = [(s, g) for _, s, g in queue_strategy(strategy_name, batch).select(
        model, np.random.default_rng(0), objects=[object_index])]
    belief = object_belief(model, object_index)
    changes = np.where(belief.decided, plan_change_values(belief), 0.0)
    chosen_changes = [float(changes[state, goal]) for state, goal in chosen]
    most = float(changes.max(initial=0.0))
    agreement = object_plan_agreement(model, object_index)
    changed, pairs = (None, int(belief.decided.sum())) if earlier is None else changed_plans(
        model, earlier, object_index)
    return StoppingAdvice(
        object_index=object_index,
        strategy=strategy_name,
        best_query=chosen[0] if chosen else None,
        best_plan_changes=chosen_changes[0] if chosen else 0.0,
        batch=tuple(chosen),
        batch_plan_changes=float(sum(chosen_changes)),
        most_plan_changes=most,
        threshold=threshold,
        plan_agreement=agreement,
        changed=changed,
        pairs=pairs,
        window=window,
        most_changed=most_changed,
        stop=not chosen or (changed is not None and changed < most_changed * pairs),
    )
