"""Scores of candidate queries (parent sets) for active learning, apart from how a strategy picks.

As modAL keeps its uncertainty measures apart from its strategies, these measures score parent
sets from the counts, the Dirichlet posterior (eq. 17) and the generated plans; `strategies`
picks from them. Each is tested alone.

- `expected_kl_reduction`: Tong & Koller's risk reduction for a parent set's Dirichlet
  posterior, in closed form; `path_gain` sums it over the parent sets a recording passes through.
- `margins`: the gap q1 - q2 between a parent set's two most probable moves.
- `flip_probabilities`, `expected_plan_changes`: how likely one more recording flips the
  generated plan's move.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from app.model.lab import LabModel, PolicyName
from app.model.planning.table import TIE_TOLERANCE, without_holds


def object_counts(model: LabModel, object_index: int) -> NDArray[np.int64]:
    """Return one object's counts N (N, N, N), axes state, goal, action."""
    n = model.n_grasps
    counts = np.zeros((n, n, n), dtype=np.int64)
    for (m, goal), part in model.observed.items():
        if m == object_index:
            counts[:, goal, :] = part
    return counts


def dirichlet_parameters(
    model: LabModel, object_index: int, policy: PolicyName = "learned"
) -> NDArray[np.float64]:
    """Return alpha = h_i q0 + N (N, N, N) of one object, axes state, goal, action.

    The Dirichlet posterior behind eq. 17 (h_i = 0 where the prior has no distribution); the
    prior alone, h_i q0, for the initial policy.
    """
    prior = model.object_policy("initial", object_index)
    strength = np.where(prior.decided, model.prior_strength[object_index], 0.0)
    alpha = strength[..., None] * prior.q
    return alpha + object_counts(model, object_index) if policy == "learned" else alpha


#: Up to this, 1 / x overflows (a subnormal pseudo-count from a tiny prior strength): 1 / max
#: rounds to 2^-1024, whose reciprocal 2^1024 is beyond max too.
_RECIPROCAL_OVERFLOWS = 1.0 / np.finfo(np.float64).max


def _log1p_reciprocal(x: NDArray[np.float64], where: NDArray[np.bool_]) -> NDArray[np.float64]:
    """ln(1 + 1/x) where `where` (0 elsewhere), without overflow.

    log1p(1/x), or ln(1 + x) - ln(x) where 1/x would overflow.
    """
    tiny = where & (x <= _RECIPROCAL_OVERFLOWS)
    normal = where & ~tiny
    result = np.log1p(np.divide(1.0, x, where=normal, out=np.zeros_like(x)), where=normal,
                      out=np.zeros_like(x))
    np.subtract(np.log1p(x), np.log(x, where=tiny, out=np.ones_like(x)), out=result, where=tiny)
    return result


def expected_kl_reduction(alpha: NDArray[np.floating]) -> NDArray[np.float64]:
    """Tong & Koller's expected risk reduction (nats) of one more observation, in closed form.

    Given Dirichlet parameters alpha (..., K), return (...); 0 where fewer than 2 alpha_k > 0.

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
    np.multiply(alpha * (alpha + 1.0), _log1p_reciprocal(alpha, positive), out=terms,
                where=positive)
    informative = positive.sum(axis=-1) > 1
    safe_total = np.where(informative, total, 1.0)
    reduction = (terms.sum(axis=-1) / (safe_total * (safe_total + 1.0))
                 - _log1p_reciprocal(safe_total, np.ones_like(safe_total, dtype=bool)))
    # Cancellation can leave a hair below 0 when the reduction is ~1e-17.
    return np.where(informative, np.maximum(reduction, 0.0), 0.0)


def path_gain(
    q: NDArray[np.floating], gain: NDArray[np.floating], horizon: int
) -> NDArray[np.float64]:
    """Return G (..., N, N), axes [object,] state, goal.

    The expected sum of `gain` over the parent sets a sequence sampled from q passes through
    within `horizon` moves (paper IV).

    q : (..., N, N, N) axes [object,] state, goal, action. gain : (..., N, N). First order: the
    gains are those of the current posterior, as if the sequence's own updates came later.
    G_r(i, f) = gain(i, f) + sum_j q(j | i, f) G_{r-1}(j, f), G_0 = 0; G is 0 at the goal.
    """
    q = np.asarray(q, dtype=np.float64)
    total = np.zeros(q.shape[:-1], dtype=np.float64)
    for _ in range(horizon):
        total = gain + np.einsum("...ifj,...jf->...if", q, total)
    return total


def margins(q: NDArray[np.floating]) -> NDArray[np.float64]:
    """q1 - q2 (..., N): the gap between each row's two most probable moves.

    Given q (..., N, N) with the state on the second-last axis and the action last; holds j == i are
    excluded; q2 = 0 for a single move, so the gap is 1 there and 0 for a row without any.
    """
    ordered = np.sort(without_holds(q), axis=-1)
    second = ordered[..., -2] if ordered.shape[-1] > 1 else 0.0
    return ordered[..., -1] - second


def flip_probabilities(alpha: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given Dirichlet parameters alpha (..., K), return F (..., K).

    For each action c, the probability that one more observation puts an action strictly above c
    that was not above it (a plan taking c, the most probable move it may take, would then take
    another).

    The next observation is k with the posterior predictive probability m_k = alpha_k / a, and
    turns alpha into alpha + e_k; the posterior mean's order is alpha's. So

        F_c = sum_{k != c, alpha_k <= alpha_c < alpha_k + 1} alpha_k / a

    (comparisons within TIE_TOLERANCE: an exact tie after the update is left to the plan's tie
    rules and not counted). F_c = 0 where alpha_c = 0 (c is not a possible choice).
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    total = alpha.sum(axis=-1, keepdims=True)
    mean = np.divide(alpha, total, out=np.zeros_like(alpha), where=total > 0)
    # overtakes[..., c, k]: observing k puts it strictly above c, where it was not.
    level = alpha[..., :, None] * (1.0 + TIE_TOLERANCE)
    overtakes = (alpha[..., None, :] <= level) & (alpha[..., None, :] + 1.0 > level)
    overtakes &= ~np.eye(alpha.shape[-1], dtype=bool)
    flips = np.einsum("...ck,...k->...c", overtakes.astype(np.float64), mean)
    return np.where(alpha > 0, flips, 0.0)


def expected_plan_changes(
    alpha: NDArray[np.floating], traffic: NDArray[np.floating]
) -> NDArray[np.float64]:
    """The expected number of plans whose choice at a parent set flips after one more observation.

    Given alpha (..., K) and traffic (..., K), how many generated plans take each action at each
    parent set, return sum_c traffic_c F_c (...) (`flip_probabilities`).
    """
    return np.sum(np.asarray(traffic, dtype=np.float64) * flip_probabilities(alpha), axis=-1)


def overtaking_moves(
    alpha: NDArray[np.floating], traffic: NDArray[np.floating], recordings: int
) -> NDArray[np.float64]:
    """sum_c traffic_c O_c (R,): the plans' moves that s more observations would overtake.

    Given alpha (R, K), traffic (R, K) (`plan_traffic`) and a number of recordings s; O_c is the
    expected number of moves k != c, not above c now, that s more observations of the parent set put
    strictly above it (comparisons as in `flip_probabilities`, which is O for s = 1, when at most
    one move can overtake).

    The s observations' counts n follow the posterior predictive, Dirichlet-multinomial
    DirMult(s, alpha); for a pair (c, k) only (n_c, n_k) matter, with the rest r = a - alpha_c -
    alpha_k pooled:

        P(n_c = x, n_k = y) = s! / (x! y! (s - x - y)!) (alpha_c)_x (alpha_k)_y (r)_(s-x-y) / (a)_s

    ((z)_n the rising factorial), and O_c = sum_{k != c} sum_{alpha_k + y > alpha_c + x} P.
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    traffic = np.asarray(traffic, dtype=np.float64)
    n_rows = alpha.shape[0]
    row, c = np.nonzero(traffic > 0)
    pair, k = np.nonzero(alpha[row] > 0)
    row, c = row[pair], c[pair]
    alpha_c, alpha_k = alpha[row, c], alpha[row, k]
    below = (alpha_k <= alpha_c * (1.0 + TIE_TOLERANCE)) & (k != c)
    row, c, alpha_c, alpha_k = row[below], c[below], alpha_c[below], alpha_k[below]
    rest = np.maximum(alpha[row].sum(axis=1) - alpha_c - alpha_k, 0.0)
    steps = np.arange(recordings + 1)
    x, y = steps[:, None], steps[None, :]
    fits = x + y <= recordings
    left = np.where(fits, recordings - x - y, 0)
    log_factorial = np.concatenate([[0.0], np.cumsum(np.log(np.arange(1, recordings + 1)))])
    multinomial = np.exp(log_factorial[recordings] - log_factorial[x] - log_factorial[y]
                         - log_factorial[left])
    chance = (multinomial * _rising(alpha_c, recordings)[:, :, None]
              * _rising(alpha_k, recordings)[:, None, :]
              * _rising(rest, recordings)[:, left]
              / _rising(alpha_c + alpha_k + rest, recordings)[:, [recordings]][:, :, None])
    overtakes = fits & (alpha_k[:, None, None] + y > (alpha_c[:, None, None] + x)
                        * (1.0 + TIE_TOLERANCE))
    per_pair = np.where(overtakes, chance, 0.0).sum(axis=(1, 2))
    return np.bincount(row, weights=traffic[row, c] * per_pair, minlength=n_rows)


def _rising(z: NDArray[np.float64], most: int) -> NDArray[np.float64]:
    """Rising factorials (z)_n = z (z + 1) ... (z + n - 1) for n = 0..most: (len(z), most + 1)."""
    factors = z[:, None] + np.arange(most)[None, :]
    return np.concatenate([np.ones((len(z), 1)), np.cumprod(factors, axis=1)], axis=1)


def object_plans(
    model: LabModel, object_index: int, policy: PolicyName = "learned"
) -> NDArray[np.int64]:
    """The generated plan (policy order) of every (start, goal) of one object under the policy.

    (N, N, D + 1), axes goal, start, step, padded with -1 (the PlanTables, cached).
    """
    return np.stack([table.chains[0] for table in
                     model.object_plan_tables(policy, "policy", object_index)]).astype(np.int64)


def plan_traffic(chains: NDArray[np.integer], pairs: NDArray[np.bool_]) -> NDArray[np.float64]:
    """T (N, N, N): how many of the counted plans take each action at each parent set.

    Given plans (N, N, D + 1), axes goal, start, step (`object_plans`) and the (start, goal) pairs
    (N, N) that count; T's axes are state, goal, action.
    """
    n = chains.shape[0]
    starts, goals = np.nonzero(pairs)
    steps = np.asarray(chains)[goals, starts]
    here, there = steps[:, :-1], steps[:, 1:]
    moved = there >= 0
    traffic = np.zeros((n, n, n))
    np.add.at(traffic, (here[moved], np.broadcast_to(goals[:, None], here.shape)[moved],
                        there[moved]), 1.0)
    return traffic


def expected_visits(
    q: NDArray[np.floating], start: int, goal: int, horizon: int
) -> NDArray[np.float64]:
    """Given one goal's q (N, N), axes state, action, return v (N).

    The expected number of times a walk of q from start visits each grasp other than the goal
    before reaching it or using up the horizon (the parent sets a recording of (start, goal)
    passes through).
    """
    current = np.eye(q.shape[0])[start]
    visits = np.zeros(q.shape[0])
    for _ in range(horizon):
        current[goal] = 0.0
        visits += current
        current = current @ q
    return visits
