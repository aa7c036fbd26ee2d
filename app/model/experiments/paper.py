"""The paper's learning experiment on the ball (IV, Figs. 8-9), with simulated subjects.

Prior strength h_i = 30 (the model's); the 20 parent sets of highest normalised entropy
(eq. 19) under the initial policy; every subject demonstrates each of them once; eq. 17 learns
from every transition of every recording, so more than 20 parent sets change. Reported: H and
H' before and after for every decided parent set, the paper's difference Delta = before -
after, which sets gained entropy (Delta < 0) and why, and the (start, goal) whose best plan
changed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.model.active.entropy import entropies
from app.model.active.scores import object_counts
from app.model.active.strategies import PAPER_BATCH
from app.model.experiments.simulation import (
    PopulationSettings,
    demonstrate,
    human_population,
    object_model,
)
from app.model.lab import LabModel
from app.model.learning import observations
from app.model.planning.table import PlannedSequence

#: Subjects recorded in the paper (IV).
PAPER_SUBJECTS = 5

#: The simulated humans of the experiment: like the default population, plus a few moves the
#: expert called impossible (what made the paper's single-action sets gain entropy).
PAPER_POPULATION = PopulationSettings(novel_fraction=0.1)

#: Entropy changes smaller than this are rounding, not learning.
_TOLERANCE = 1e-12


@dataclass(frozen=True, slots=True)
class EntropyChange:
    """One decided parent set of the object: entropies before and after learning (eqs. 18-19).

    reason (only where H' grew): "single-action" (one possible move before: H' was 0),
    "new-action" (a move outside the prior's support was demonstrated) or "flatter" (the same
    moves, closer to uniform)."""

    state: int
    goal: int
    normalized_before: float
    normalized_after: float
    entropy_before: float
    entropy_after: float
    actions_before: int
    actions_after: int
    observations: int
    queried: bool
    reason: str

    @property
    def delta(self) -> float:
        """The paper's Delta_entropy = H'_before - H'_after (Fig. 8; < 0: entropy grew)."""
        return self.normalized_before - self.normalized_after


@dataclass(frozen=True, slots=True)
class Recording:
    """One simulated demonstration: subject number (0-based) and grasp indices."""

    subject: int
    grasps: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class PlanChange:
    """A (start, goal) whose best sequence under the learned policy differs from the initial's."""

    start: int
    goal: int
    before: PlannedSequence
    after: PlannedSequence


@dataclass(frozen=True, slots=True)
class PaperBallResult:
    """Everything behind Figs. 8 and 9; grasp indices are 0-based."""

    object_index: int
    prior_strength: float
    queried: tuple[tuple[int, int], ...]
    recordings: tuple[Recording, ...]
    changes: tuple[EntropyChange, ...]
    plan_changes: tuple[PlanChange, ...]

    @property
    def modified(self) -> tuple[EntropyChange, ...]:
        """The parent sets some recording passed through."""
        return tuple(c for c in self.changes if c.observations > 0)

    @property
    def gained(self) -> tuple[EntropyChange, ...]:
        """The parent sets whose H' grew (Delta < 0)."""
        return tuple(c for c in self.changes if c.reason)

    def gained_reasons(self) -> dict[str, int]:
        """How many parent sets gained entropy, by reason."""
        reasons: dict[str, int] = {}
        for change in self.gained:
            reasons[change.reason] = reasons.get(change.reason, 0) + 1
        return reasons


def paper_ball_experiment(
    model: LabModel,
    object_index: int,
    rng: np.random.Generator,
    *,
    queries: int = PAPER_BATCH,
    subjects: int = PAPER_SUBJECTS,
    population: PopulationSettings = PAPER_POPULATION,
) -> PaperBallResult:
    """Run the paper's experiment (IV) on one object of a model without demonstrations.

    The paper's model has h_i = 30 everywhere.
    """
    if any(m == object_index for m, _ in model.observed):
        raise ValueError("the experiment starts from the initial policy: the object has counts")
    lab = object_model(model, object_index)
    ranked = lab.ranked_parent_sets("initial", 0)
    chosen = tuple(zip(ranked.state[:queries].tolist(), ranked.goal[:queries].tolist(),
                       strict=True))
    people = human_population(lab.prior, lab.success, subjects, rng, population)
    learned, recordings = lab, []
    for subject_index, subject in enumerate(people.subjects):
        for start, goal in chosen:
            grasps = demonstrate(subject, 0, start, goal, lab.horizon, rng)
            learned = learned.with_observations(0, observations(grasps, lab.horizon))
            recordings.append(Recording(subject_index, grasps))
    return PaperBallResult(
        object_index=object_index,
        prior_strength=float(np.max(lab.prior_strength)),
        queried=chosen,
        recordings=tuple(recordings),
        changes=_entropy_changes(lab, learned, set(chosen)),
        plan_changes=_plan_changes(lab, learned),
    )


def _entropy_changes(
    lab: LabModel, learned: LabModel, queried: set[tuple[int, int]]
) -> tuple[EntropyChange, ...]:
    """An EntropyChange for every decided parent set of a one-object lab, by state and goal."""
    before = entropies(lab.object_policy("initial", 0).q)
    after_policy = learned.object_policy("learned", 0)
    after = entropies(after_policy.q)
    counts = object_counts(learned, 0).sum(axis=-1)
    changes = []
    for state, goal in np.argwhere(after_policy.decided).tolist():
        k_before, k_after = int(before.actions[state, goal]), int(after.actions[state, goal])
        h_before = float(before.normalized[state, goal])
        h_after = float(after.normalized[state, goal])
        reason = ""
        if h_after > h_before + _TOLERANCE:
            reason = ("single-action" if k_before <= 1 else
                      "new-action" if k_after > k_before else "flatter")
        changes.append(EntropyChange(
            state=state, goal=goal, normalized_before=h_before, normalized_after=h_after,
            entropy_before=float(before.entropy[state, goal]),
            entropy_after=float(after.entropy[state, goal]),
            actions_before=k_before, actions_after=k_after,
            observations=int(counts[state, goal]), queried=(state, goal) in queried,
            reason=reason,
        ))
    return tuple(changes)


def _plan_changes(lab: LabModel, learned: LabModel) -> tuple[PlanChange, ...]:
    """Return the (start, goal) of a one-object lab whose best plan changed.

    Only goals some recording ended at can change, since a plan for goal f reads only the slice
    (., f).
    """
    decided = lab.object_policy("initial", 0).decided
    found = []
    for goal in sorted({f for _, f in learned.observed}):
        for start in np.flatnonzero(decided[:, goal]).tolist():
            before = lab.plan("initial", 0, start, goal)
            after = learned.plan("learned", 0, start, goal)
            if before and after and before[0].grasps != after[0].grasps:
                found.append(PlanChange(start, goal, before[0], after[0]))
    return tuple(found)
