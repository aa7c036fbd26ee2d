"""Query strategies for active learning: which parent sets to record next (III-B.2).

A query is a parent set (start, goal) of one object; a strategy scores every DECIDED parent set
of the object and a batch is its k best distinct ones (the paper recorded a batch of 20).

- ``entropy``: the paper's normalised entropy H' of the learned policy (eqs. 18-19).
- ``random``: uniform over the decided parent sets (baseline).
- ``expected-kl``: Tong & Koller's risk reduction for the queried parent set's Dirichlet
  posterior (eq. 17), in closed form (`expected_kl_reduction`).
- ``expected-kl-path``: the same reduction summed over every parent set the recorded sequence
  is expected to pass through (a demonstration updates all of them, paper IV).

H' measures how spread the humans' choice is, which more recordings do not shrink; the expected
KL reduction measures how much one more recording is expected to move the estimate, which falls
like (K - 1) / (2 (h_i + N_i)^2) as a parent set is recorded.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.lab import LabModel

#: Scores (N, N), axes state, goal, for one object; -inf where the parent set is not DECIDED.
Scorer = Callable[[LabModel, int, np.random.Generator], NDArray[np.float64]]


def object_counts(model: LabModel, object_index: int) -> NDArray[np.int64]:
    """Return one object's counts N (N, N, N), axes state, goal, action."""
    n = model.n_grasps
    counts = np.zeros((n, n, n), dtype=np.int64)
    for (m, goal), part in model.observed.items():
        if m == object_index:
            counts[:, goal, :] = part
    return counts


def dirichlet_parameters(model: LabModel, object_index: int) -> NDArray[np.float64]:
    """Return alpha = h_i q0 + N (N, N, N) of one object, axes state, goal, action: the
    Dirichlet posterior behind eq. 17 (h_i = 0 where the prior has no distribution)."""
    prior = model.object_policy("initial", object_index)
    strength = np.where(prior.decided, model.prior_strength[object_index], 0.0)
    return strength[..., None] * prior.q + object_counts(model, object_index)


def expected_kl_reduction(alpha: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given Dirichlet parameters alpha (..., K), return Tong & Koller's expected risk reduction
    (...) of one more observation, in nats (closed form; 0 where fewer than 2 alpha_k > 0).

    Derivation. Let a = sum_k alpha_k and m = alpha / a the posterior mean (eq. 17). The risk of
    m under KL loss is R(alpha) = E_{theta ~ Dir(alpha)} KL(theta || m). One more observation k,
    drawn from the posterior predictive P(k) = m_k, gives Dir(alpha + e_k) with mean
    m'_k = (alpha + e_k) / (a + 1). The criterion is dR = R(alpha) - sum_k m_k R(alpha + e_k).

    Since KL(theta || m) = sum_j theta_j ln theta_j - sum_j theta_j ln m_j and E[theta] = m,
    R(alpha) = E[sum_j theta_j ln theta_j] + H(m). Drawing theta ~ Dir(alpha) then k ~ theta is
    the same joint law as k ~ m then theta ~ Dir(alpha + e_k), so sum_k m_k E_{alpha + e_k}[f] =
    E_alpha[f] and the first terms cancel: dR = H(m) - sum_k m_k H(m'_k). As sum_k m_k m'_k = m,
    this is dR = sum_k m_k KL(m'_k || m): the expected KL between the posterior mean after one
    more observation and the current one. In m'_k every coordinate is m_j a / (a + 1) except the
    k-th, (alpha_k + 1) / (a + 1), so KL(m'_k || m) = -ln(1 + 1/a) + (alpha_k + 1) / (a + 1)
    ln(1 + 1/alpha_k), and

        dR = sum_k alpha_k (alpha_k + 1) ln(1 + 1/alpha_k) / (a (a + 1)) - ln(1 + 1/a),

    non-negative (H is concave), 0 for a single possible action, ~ (K - 1) / (2 a^2) for large a.
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    positive = alpha > 0
    total = alpha.sum(axis=-1)
    terms = np.zeros_like(alpha)
    np.multiply(alpha * (alpha + 1.0), np.log1p(np.divide(1.0, alpha, where=positive,
                out=np.zeros_like(alpha))), out=terms, where=positive)
    informative = positive.sum(axis=-1) > 1
    safe_total = np.where(informative, total, 1.0)
    reduction = terms.sum(axis=-1) / (safe_total * (safe_total + 1.0)) - np.log1p(1.0 / safe_total)
    # Cancellation can leave a hair below 0 when the reduction is ~1e-17.
    return np.where(informative, np.maximum(reduction, 0.0), 0.0)


def path_gain(
    q: NDArray[np.floating], gain: NDArray[np.floating], horizon: int
) -> NDArray[np.float64]:
    """Return G (..., N, N), axes [object,] state, goal: the expected sum of `gain` over the parent
    sets a sequence sampled from q passes through within `horizon` moves (paper IV).

    q : (..., N, N, N) axes [object,] state, goal, action. gain : (..., N, N). First order: the
    gains are those of the current posterior, as if the sequence's own updates came later.
    G_r(i, f) = gain(i, f) + sum_j q(j | i, f) G_{r-1}(j, f), G_0 = 0; G is 0 at the goal.
    """
    q = np.asarray(q, dtype=np.float64)
    total = np.zeros(q.shape[:-1], dtype=np.float64)
    for _ in range(horizon):
        total = gain + np.einsum("...ifj,...jf->...if", q, total)
    return total


def entropy_scores(
    model: LabModel, object_index: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Minus the rank by H' (eq. 19) of the learned policy in `LabModel.ranked_parent_sets` (so
    batches match the /queries ranking, ties included), -inf where not decided."""
    ranked = model.ranked_parent_sets("learned", object_index)
    scores = np.full((model.n_grasps, model.n_grasps), -np.inf)
    scores[ranked.state, ranked.goal] = -np.arange(len(ranked), dtype=np.float64)
    return scores


def random_scores(
    model: LabModel, object_index: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Uniform random scores (a random batch), -inf where not decided."""
    decided = model.object_policy("learned", object_index).decided
    return np.where(decided, rng.random(decided.shape), -np.inf)


def expected_kl_scores(
    model: LabModel, object_index: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Tong & Koller's expected KL reduction of the queried parent set, -inf where not decided."""
    decided = model.object_policy("learned", object_index).decided
    gain = expected_kl_reduction(dirichlet_parameters(model, object_index))
    return np.where(decided, gain, -np.inf)


def expected_kl_path_scores(
    model: LabModel, object_index: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Expected KL reduction summed along the expected recording, -inf where not decided."""
    decided = model.object_policy("learned", object_index).decided
    return np.where(decided, query_gains(model, object_index), -np.inf)


def query_gains(model: LabModel, object_index: int) -> NDArray[np.float64]:
    """Return (N, N), axes start, goal: the expected KL reduction (nats) one recording of each
    query of the object brings over all the parent sets it passes through; 0 where not decided."""
    learned = model.object_policy("learned", object_index)
    gain = np.where(learned.decided,
                    expected_kl_reduction(dirichlet_parameters(model, object_index)), 0.0)
    return np.where(learned.decided, path_gain(learned.q, gain, model.horizon), 0.0)


def top_queries(scores: NDArray[np.floating], k: int) -> list[tuple[int, int]]:
    """Given scores (N, N) axes state, goal (-inf: not a query), return the k best distinct
    (state, goal), best first; ties by state then goal ascending."""
    if k < 1:
        raise ValueError("batch size must be >= 1")
    states, goals = np.nonzero(np.isfinite(scores))
    order = np.lexsort((goals, states, -scores[states, goals]))[:k]
    return [(int(states[i]), int(goals[i])) for i in order]


@dataclass(frozen=True, slots=True)
class Strategy:
    """A named query strategy: its scorer and how many distinct queries it picks at a time."""

    name: str
    score: Scorer
    batch: int = 1

    def select(
        self, model: LabModel, object_index: int, rng: np.random.Generator, k: int | None = None
    ) -> list[tuple[int, int]]:
        """Return the next batch (k, default self.batch) of distinct (state, goal) queries."""
        return top_queries(self.score(model, object_index, rng), self.batch if k is None else k)


#: Batch size of the paper's experiment (IV: the 20 highest-entropy parent sets).
PAPER_BATCH = 20

_SCORERS: dict[str, Scorer] = {
    "entropy": entropy_scores,
    "random": random_scores,
    "expected-kl": expected_kl_scores,
    "expected-kl-path": expected_kl_path_scores,
}

STRATEGY_NAMES: tuple[str, ...] = tuple(_SCORERS) + tuple(f"batch-{name}" for name in _SCORERS)


def strategy(name: str, batch: int = PAPER_BATCH) -> Strategy:
    """Return the strategy called `name`; ``batch-X`` is X choosing `batch` queries at a time."""
    base = name.removeprefix("batch-")
    if name not in STRATEGY_NAMES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(STRATEGY_NAMES)}")
    return Strategy(name=name, score=_SCORERS[base], batch=batch if name != base else 1)
