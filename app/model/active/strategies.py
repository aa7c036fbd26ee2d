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

Aimed at plans (the generated plan takes each parent set's most probable move):
- ``margin``: minus the gap q1 - q2 between a parent set's two most probable moves under the
  learned policy (`margins`): where the generated plan's choice is least sure.
- ``expected-plan-change``: the expected number of the object's generated plans whose choice
  flips after one more recording of the query, over the parent sets it passes through
  (`expected_plan_changes`, `path_gain`); ties (all queries at 0 once no single recording can
  flip a plan's move) go to the expected-kl-path value.

``batch-X`` takes the top k of X at once (as the paper's batch of 20); ``joint-X`` chooses the k
jointly: greedily, each next query scored as if the ones already chosen had been recorded with
their expected transitions (`ObjectBelief.after`), so k stations do not all ask what one
recording would settle.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from app.model.active.entropy import entropies
from app.model.lab import LabModel, PolicyName
from app.model.planning.table import TIE_TOLERANCE, without_holds

#: Values (N, N), axes start, goal, of every query of one object's belief (0 where not decided).
BeliefScorer = Callable[["ObjectBelief"], NDArray[np.float64]]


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
    """Return alpha = h_i q0 + N (N, N, N) of one object, axes state, goal, action: the
    Dirichlet posterior behind eq. 17 (h_i = 0 where the prior has no distribution); the prior
    alone, h_i q0, for the initial policy."""
    prior = model.object_policy("initial", object_index)
    strength = np.where(prior.decided, model.prior_strength[object_index], 0.0)
    alpha = strength[..., None] * prior.q
    return alpha + object_counts(model, object_index) if policy == "learned" else alpha


#: Up to this, 1 / x overflows (a subnormal pseudo-count from a tiny prior strength): 1 / max
#: rounds to 2^-1024, whose reciprocal 2^1024 is beyond max too.
_RECIPROCAL_OVERFLOWS = 1.0 / np.finfo(np.float64).max


def _log1p_reciprocal(x: NDArray[np.float64], where: NDArray[np.bool_]) -> NDArray[np.float64]:
    """ln(1 + 1/x) where `where` (0 elsewhere): log1p(1/x), or ln(1 + x) - ln(x) where 1/x
    would overflow."""
    tiny = where & (x <= _RECIPROCAL_OVERFLOWS)
    normal = where & ~tiny
    result = np.log1p(np.divide(1.0, x, where=normal, out=np.zeros_like(x)), where=normal,
                      out=np.zeros_like(x))
    np.subtract(np.log1p(x), np.log(x, where=tiny, out=np.ones_like(x)), out=result, where=tiny)
    return result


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


def margins(q: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given q (..., N, N) with the state on the second-last axis and the action last, return
    q1 - q2 (..., N), the gap between each row's two most probable moves (holds j == i excluded;
    q2 = 0 for a single move, so the gap is 1 there and 0 for a row without any)."""
    ordered = np.sort(without_holds(q), axis=-1)
    second = ordered[..., -2] if ordered.shape[-1] > 1 else 0.0
    return ordered[..., -1] - second


def flip_probabilities(alpha: NDArray[np.floating]) -> NDArray[np.float64]:
    """Given Dirichlet parameters alpha (..., K), return F (..., K): for each action c, the
    probability that one more observation puts an action strictly above c that was not above it
    (a plan taking c, the most probable move it may take, would then take another).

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
    """Given alpha (..., K) and traffic (..., K), how many generated plans take each action at
    each parent set, return sum_c traffic_c F_c (...) (`flip_probabilities`): the expected
    number of plans whose choice at the parent set flips after one more observation of it."""
    return np.sum(np.asarray(traffic, dtype=np.float64) * flip_probabilities(alpha), axis=-1)


def overtaking_moves(
    alpha: NDArray[np.floating], traffic: NDArray[np.floating], recordings: int
) -> NDArray[np.float64]:
    """Given alpha (R, K), traffic (R, K) (`plan_traffic`) and a number of recordings s, return
    sum_c traffic_c O_c (R,): O_c the expected number of moves k != c, not above c now, that s
    more observations of the parent set put strictly above it (comparisons as in
    `flip_probabilities`, which is O for s = 1, when at most one move can overtake).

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
    """The generated plan (policy order) of every (start, goal) of one object under the policy:
    (N, N, D + 1), axes goal, start, step, padded with -1 (the PlanTables, cached)."""
    return np.stack([table.chains[0] for table in
                     model.object_plan_tables(policy, "policy", object_index)]).astype(np.int64)


def plan_traffic(chains: NDArray[np.integer], pairs: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Given plans (N, N, D + 1), axes goal, start, step (`object_plans`) and the (start, goal)
    pairs (N, N) that count, return T (N, N, N), axes state, goal, action: how many of their
    plans take the action at the parent set."""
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
    """Given one goal's q (N, N), axes state, action, return v (N): the expected number of times
    a walk of q from start visits each grasp other than the goal before reaching it or using
    up the horizon (the parent sets a recording of (start, goal) passes through)."""
    current = np.eye(q.shape[0])[start]
    visits = np.zeros(q.shape[0])
    for _ in range(horizon):
        current[goal] = 0.0
        visits += current
        current = current @ q
    return visits


@dataclass(frozen=True, slots=True)
class ObjectBelief:
    """What the strategies aimed at plans know of one object: the Dirichlet parameters alpha
    (N, N, N), axes state, goal, action (eq. 17), the decided parent sets (N, N), the horizon D
    and the moves of the generated plans (`plan_traffic`, (N, N, N); None when not needed)."""

    alpha: NDArray[np.float64]
    decided: NDArray[np.bool_]
    horizon: int
    traffic: NDArray[np.float64] | None = None

    @property
    def q(self) -> NDArray[np.float64]:
        """The posterior mean alpha / sum alpha (eq. 17), 0 where not decided."""
        total = self.alpha.sum(axis=-1, keepdims=True)
        keep = (total > 0) & self.decided[..., None]
        return np.divide(self.alpha, total, out=np.zeros_like(self.alpha), where=keep)

    def of_goal(self, goal: int) -> ObjectBelief:
        """The belief restricted to one goal: arrays (N, 1, N) and (N, 1), the goal axis kept."""
        part = slice(goal, goal + 1)
        return replace(self, alpha=self.alpha[:, part], decided=self.decided[:, part],
                       traffic=None if self.traffic is None else self.traffic[:, part])

    def after(self, start: int, goal: int) -> ObjectBelief:
        """The belief as if (start, goal) had been recorded with its expected transitions: the
        expected visits v(i) (`expected_visits`) times q(j | i, goal) added to alpha[:, goal]
        (holds excluded: a demonstration never records one). The plans stay: they change only
        with real recordings."""
        q = without_holds(self.q[:, goal, :])
        alpha = self.alpha.copy()
        alpha[:, goal, :] += expected_visits(q, start, goal, self.horizon)[:, None] * q
        return replace(self, alpha=alpha)


def object_belief(
    model: LabModel, object_index: int, *, plans: bool = True, policy: PolicyName = "learned"
) -> ObjectBelief:
    """The belief of one object of the model under a policy: its Dirichlet parameters, decided
    sets and (unless `plans` is False) its plans' traffic (kept with the model)."""
    return model.derived(object_index, ("belief", plans, policy),
                         lambda: _object_belief(model, object_index, plans, policy))


def _object_belief(
    model: LabModel, object_index: int, plans: bool, policy: PolicyName
) -> ObjectBelief:
    """`object_belief`, computed."""
    decided = model.object_policy(policy, object_index).decided
    traffic = plan_traffic(object_plans(model, object_index, policy), decided) if plans else None
    return ObjectBelief(alpha=dirichlet_parameters(model, object_index, policy), decided=decided,
                        horizon=model.horizon, traffic=traffic)


def kl_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected KL reduction (nats) of one more observation of each parent set itself."""
    return np.where(belief.decided, expected_kl_reduction(belief.alpha), 0.0)


def kl_path_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected KL reduction (nats) of a recording of each query over the parent sets it passes
    through (`path_gain`)."""
    return np.where(belief.decided, path_gain(belief.q, kl_values(belief), belief.horizon), 0.0)


def plan_change_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected number of generated plans whose choice flips after one recording of each query:
    `expected_plan_changes` of every parent set, summed along the recording (`path_gain`)."""
    if belief.traffic is None:
        raise ValueError("this belief was built without the plans' traffic")
    flips = np.zeros(belief.decided.shape)
    decided = belief.decided
    flips[decided] = expected_plan_changes(belief.alpha[decided], belief.traffic[decided])
    return np.where(belief.decided, path_gain(belief.q, flips, belief.horizon), 0.0)


#: Recordings of a parent set `plan_change_ahead_values` looks ahead over.
LOOKAHEAD_RECORDINGS = 10


def plan_change_ahead_values(belief: ObjectBelief) -> NDArray[np.float64]:
    """Expected plan changes per recording over the next L = LOOKAHEAD_RECORDINGS recordings of
    each parent set: sum_c traffic_c O_c / L (`overtaking_moves`, the moves L observations put
    above the plans' move c), summed along a recording of each query (`path_gain`). Where plans
    may yet change, not only where a single recording changes them; L = 1 is
    `plan_change_values`."""
    if belief.traffic is None:
        raise ValueError("this belief was built without the plans' traffic")
    changes = np.zeros(belief.decided.shape)
    decided = belief.decided
    changes[decided] = overtaking_moves(belief.alpha[decided], belief.traffic[decided],
                                        LOOKAHEAD_RECORDINGS) / LOOKAHEAD_RECORDINGS
    return np.where(decided, path_gain(belief.q, changes, belief.horizon), 0.0)


def _entropy_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """H' (eq. 19) of the policy, ties to the higher H (eq. 18): the paper's ranking."""
    values = entropies(model.object_policy(policy, object_index).q)
    return values.normalized, values.entropy


def _random_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Uniform random values (a random batch)."""
    n = model.n_grasps
    return rng.random((n, n)), np.zeros((n, n))


def _margin_values(
    model: LabModel, object_index: int, rng: np.random.Generator, policy: PolicyName
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Minus the margin q1 - q2 of the policy (`margins`): the least sure choice first."""
    chosen = model.object_policy(policy, object_index)
    return -margins(chosen.q), np.zeros(chosen.decided.shape)


#: Strategies that look at the learned policy only: (primary, tie-breaking) values (N, N).
_POLICY_VALUES: dict[str, Callable[[LabModel, int, np.random.Generator, PolicyName],
                                   tuple[NDArray[np.float64], NDArray[np.float64]]]] = {
    "entropy": _entropy_values,
    "random": _random_values,
    "margin": _margin_values,
}

#: The strategies that score a belief, so that a batch of them can be chosen jointly.
BELIEF_SCORERS: dict[str, BeliefScorer] = {
    "expected-kl": kl_values,
    "expected-kl-path": kl_path_values,
    "expected-plan-change": plan_change_values,
    "expected-plan-change-ahead": plan_change_ahead_values,
}

#: Tie-breaking values of belief strategies: expected plan changes are 0 for every query once
#: no recording can flip a plan's move, and would then ask the first query forever.
_BELIEF_TIES: dict[str, BeliefScorer] = {"expected-plan-change": kl_path_values,
                                         "expected-plan-change-ahead": kl_path_values}

#: The belief strategies that need the plans' traffic.
PLAN_STRATEGIES = frozenset({"expected-plan-change", "expected-plan-change-ahead"})

#: The one-at-a-time strategies.
BASE_STRATEGIES: tuple[str, ...] = (*_POLICY_VALUES, *BELIEF_SCORERS)

#: Pending queries per object: leased to a station, or already in the batch being chosen.
Pending = Mapping[int, Sequence[tuple[int, int]]]


@dataclass(frozen=True, slots=True)
class RankedQueries:
    """Queries of a lab, best first: object, state and goal indices (K,) and each one's value
    under the strategy (K,), comparable across objects (H', -margin, nats or plan changes)."""

    object_index: NDArray[np.int64]
    state: NDArray[np.int64]
    goal: NDArray[np.int64]
    score: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.state)

    def first(self, k: int) -> list[tuple[int, int, int]]:
        """The first k queries as (object, state, goal)."""
        return list(zip(self.object_index[:k].tolist(), self.state[:k].tolist(),
                        self.goal[:k].tolist(), strict=True))


def _beliefs(
    model: LabModel, objects: Sequence[int], pending: Pending, name: str,
    policy: PolicyName = "learned",
) -> dict[int, ObjectBelief]:
    """Each object's belief for the strategy `name` after its pending queries
    (`ObjectBelief.after`)."""
    beliefs = {}
    for m in objects:
        belief = object_belief(model, m, plans=name in PLAN_STRATEGIES, policy=policy)
        for start, goal in pending.get(m, ()):
            belief = belief.after(start, goal)
        beliefs[m] = belief
    return beliefs


def rank_queries(
    model: LabModel, name: str, rng: np.random.Generator, *,
    objects: Sequence[int] | None = None, pending: Pending | None = None,
    policy: PolicyName = "learned",
) -> RankedQueries:
    """Every decided parent set of the objects (default: all) that is not pending, by the value
    of the one-at-a-time strategy `name` under the policy (belief strategies: after the pending
    queries), best first; ties by the tie-breaking value (entropy: H), then object, state and
    goal ascending."""
    if name not in BASE_STRATEGIES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(BASE_STRATEGIES)}")
    objects = range(model.n_objects) if objects is None else objects
    pending = pending or {}
    beliefs = _beliefs(model, objects, pending, name, policy) if name in BELIEF_SCORERS else {}
    parts = []
    for m in objects:
        decided = model.object_policy(policy, m).decided.copy()
        for start, goal in pending.get(m, ()):
            decided[start, goal] = False
        if name in BELIEF_SCORERS and not pending.get(m):
            # Kept with the model: the next request of the same revision ranks by lookup.
            primary, secondary = model.derived(m, ("values", name, policy),
                                               lambda m=m: belief_values(name, beliefs[m]))
        elif name in BELIEF_SCORERS:
            primary, secondary = belief_values(name, beliefs[m])
        else:
            primary, secondary = _POLICY_VALUES[name](model, m, rng, policy)
        states, goals = np.nonzero(decided)
        parts.append((np.full(len(states), m), states, goals, primary[states, goals],
                      secondary[states, goals]))
    m, states, goals, primary, secondary = (np.concatenate(column) for column in zip(*parts))
    order = np.lexsort((goals, states, m, -secondary, -primary))
    return RankedQueries(m[order].astype(np.int64), states[order].astype(np.int64),
                         goals[order].astype(np.int64), primary[order].astype(np.float64))


def belief_values(
    name: str, belief: ObjectBelief
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The (primary, tie-breaking) values (N, N) of the belief strategy `name`."""
    tie = _BELIEF_TIES.get(name)
    return (BELIEF_SCORERS[name](belief),
            tie(belief) if tie is not None else np.zeros(belief.decided.shape))


def joint_queries(
    beliefs: Mapping[int, ObjectBelief], name: str, k: int, pending: Pending | None = None,
) -> list[tuple[int, int, int]]:
    """Return up to k distinct (object, state, goal) chosen jointly: greedily, each the best by
    the belief strategy `name` (`belief_values`) of the beliefs after the `pending` queries and
    the ones already chosen (`ObjectBelief.after`); ties by object, state, goal ascending."""
    if k < 1:
        raise ValueError("batch size must be >= 1")
    pending = pending or {}
    beliefs, taken, values = dict(beliefs), {}, {}
    for m, belief in beliefs.items():
        taken[m] = np.zeros_like(belief.decided)
        for start, goal in pending.get(m, ()):
            belief = belief.after(start, goal)
            taken[m][start, goal] = True
        beliefs[m] = belief
        values[m] = tuple(v.copy() for v in belief_values(name, belief))

    def best_of(m: int) -> tuple[float, float, int, int, int] | None:
        """The best free query of object m as a sort key (higher first) with its indices."""
        primary, secondary = values[m]
        states, goals = np.nonzero(beliefs[m].decided & ~taken[m])
        if not states.size:
            return None
        i = np.lexsort((goals, states, -secondary[states, goals], -primary[states, goals]))[0]
        state, goal = int(states[i]), int(goals[i])
        return float(primary[state, goal]), float(secondary[state, goal]), -m, state, goal

    candidates = {m: best_of(m) for m in beliefs}
    chosen: list[tuple[int, int, int]] = []
    while len(chosen) < k:
        found = [c for c in candidates.values() if c is not None]
        if not found:
            break
        _, _, negative_m, state, goal = max(found, key=lambda c: c[:3])
        m = -negative_m
        chosen.append((m, state, goal))
        taken[m][state, goal] = True
        beliefs[m] = beliefs[m].after(state, goal)
        # A recording of (state, goal) changes alpha of that goal only, and every value of a
        # query depends on its own goal's parent sets alone.
        for column, updated in zip(values[m], belief_values(name, beliefs[m].of_goal(goal)),
                                   strict=True):
            column[:, goal] = updated[:, 0]
        candidates[m] = best_of(m)
    return chosen


@dataclass(frozen=True, slots=True)
class Strategy:
    """A named query strategy: its one-at-a-time ranking (`base`), how many distinct queries it
    picks at a time, and whether a batch is chosen jointly (``joint-``) or as the top k."""

    name: str
    base: str
    batch: int = 1
    joint: bool = False

    def select(
        self, model: LabModel, rng: np.random.Generator, k: int | None = None, *,
        objects: Sequence[int] | None = None, pending: Pending | None = None,
    ) -> list[tuple[int, int, int]]:
        """Return the next batch (k, default self.batch) of distinct (object, state, goal)
        queries of the objects (default: all), none of them pending."""
        size = self.batch if k is None else k
        if size < 1:
            raise ValueError("batch size must be >= 1")
        if self.joint:
            objects = range(model.n_objects) if objects is None else objects
            return joint_queries(_beliefs(model, objects, {}, self.base), self.base, size,
                                 pending)
        return rank_queries(model, self.base, rng, objects=objects, pending=pending).first(size)


#: Batch size of the paper's experiment (IV: the 20 highest-entropy parent sets).
PAPER_BATCH = 20

STRATEGY_NAMES: tuple[str, ...] = (BASE_STRATEGIES
                                   + tuple(f"batch-{name}" for name in BASE_STRATEGIES)
                                   + tuple(f"joint-{name}" for name in BELIEF_SCORERS))


#: The strategies a lab's Record queue can use (`query_strategy` setting): all but random.
QueryStrategy = Literal["entropy", "margin", "expected-kl", "expected-kl-path",
                        "expected-plan-change", "expected-plan-change-ahead"]
QUEUE_STRATEGIES: tuple[QueryStrategy, ...] = get_args(QueryStrategy)

#: The queue's strategy when the lab has not chosen one (from the simulations: README,
#: "Learning science").
DEFAULT_QUEUE_STRATEGY: QueryStrategy = "expected-plan-change-ahead"


def queue_strategy(name: str, batch: int = 1) -> Strategy:
    """The queue's strategy `name` choosing `batch` queries, as k stations are given them:
    jointly where the strategy scores a belief (``joint-``), else its top k."""
    if name not in QUEUE_STRATEGIES:
        raise ValueError(f"unknown query strategy {name!r}; choose one of "
                         f"{', '.join(QUEUE_STRATEGIES)}")
    return strategy(f"joint-{name}" if name in BELIEF_SCORERS else f"batch-{name}", batch)


def strategy(name: str, batch: int = PAPER_BATCH) -> Strategy:
    """Return the strategy called `name`; ``batch-X`` is X choosing its top `batch` queries at a
    time, ``joint-X`` X choosing `batch` queries jointly (`joint_queries`)."""
    if name not in STRATEGY_NAMES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(STRATEGY_NAMES)}")
    base = name.removeprefix("batch-").removeprefix("joint-")
    return Strategy(name=name, base=base, batch=batch if name != base else 1,
                    joint=name.startswith("joint-"))
