"""Success probabilities inferred from demonstrations.

The p for which q ~ Q*(p) explains them (paper V: "indirect techniques to infer state transition
probabilities from the human policy").

Model. Humans choose by the policy the optimal action values give (eqs. 13-16):

    q_p(j | i, f) = p_ij V(j, f) / sum_j' p_ij' V(j', f),   j != i, i != f,

V = V_{D-1} the best probability of reaching f from j within D - 1 moves (`mdp.reach_values`,
the max over chains of the product of p). The lab keeps a demonstration only when it reaches its
goal within D moves (`learning.observations`), so a demonstration g_0 ... g_L = f is a walk of
q_p conditioned on that:

    P(g | g_0, f) = prod_t q_p(g_t+1 | g_t, f) / R_D(g_0, f),

R_D the probability that a walk of q_p from g_0 reaches f within D moves
(`simulation.reach_probability`). Over all demonstrations of an object the counts N_ijf of eq. 17
and the starts S_if are sufficient; S needs no record of its own, since a demonstration is a path
and leaves its start once more than it enters it: S_if = sum_j N_ijf - sum_k N_kif (i != f).

Prior. Per free cell, as a density of theta = logit p: with probability 1 - d the expert's class
is right, p ~ Beta(s P, s (1 - P)) (the robot's prior, `robot.success_posterior`; P the class
probability, 0.8 easy, 0.2 complex), and with probability d ("doubt") it may be wrong,
p ~ Beta(2 P, 2 (1 - P)) (one imaginary success and failure); a move the expert calls impossible
(P = 0) that subjects made has Beta(1, 1) alone. Both components peak at P, so without
demonstrations p = P. Estimate: the maximum a posteriori of theta,

    theta* = argmax  sum N log q_p - sum S log R_D + sum log pi(theta),
    pi(theta) = (1 - d) Beta_theta(p; sP, s(1-P)) + d Beta_theta(p; 2P, 2(1-P)),
    Beta_theta(p; a, b) = p^a (1 - p)^b / B(a, b)   (the Beta density carried to theta).

A cell is free when P > 0 or some demonstration made the move; the others stay at p = 0 (their
MAP: every choice that did not take the move pushes its p down, to 0). Gradient, with
A_ifj = N_ifj - N_if q_ifj - q_ifj (G_ifj - sum_j' q_ifj' G_ifj') (G the gradient of
sum S log R_D in q) and B_jf = sum_i A_ifj:

    d/d log p_kl = sum_f A_kfl + sum_{j,f on whose best chain k -> l lies} B_jf,
    d/d theta_kl = (1 - p_kl) d/d log p_kl + d log pi / d theta_kl

(the best chain is V's argmax, so d log V(j, f) / d log p_kl is 1 on it, 0 off it). L-BFGS
ascends it.

Identifiability. For any potential phi over an object's grasps, p'_ij = p_ij e^(phi_i - phi_j)
multiplies every chain from j to f by e^(phi_j - phi_f), so every q_p(j | i, f) and every R_D is
unchanged: demonstrations never fix these N - 1 directions per object (they fix the ratio of
the products of p along any two chains with the same ends, so products around cycles and a
direct move against a detour, which fixes the overall level); the prior fixes them, and bounds
p' <= 1. Plans by success (the best chain from start to goal) are the same for p and p': they
depend only on what the data fix. Nor do they fix a cell no parent set's choice weighs: a move
out of a grasp nobody was in, or one whose row never led to an observed goal.

Uncertainty. The Laplace approximation at the MAP: the Gauss-Newton (Fisher) information of the
counts' multinomials in theta plus minus the prior's curvature, inverted per object over
its free cells (the rejection term's curvature is left out); the standard deviation of theta is
the root of its diagonal. Along the unfixed directions only the prior's curvature remains, so
the standard deviation there is the prior's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.model.active.scores import object_counts
from app.model.lab import LabModel, build_lab_model

#: Imaginary trials behind the expert's class of each p (chosen in docs/inference.md).
DEFAULT_INFERENCE_PRIOR_STRENGTH = 60.0

#: The prior chance that the expert's class of a transition is wrong.
DEFAULT_EXPERT_DOUBT = 0.2

#: Imaginary trials behind a class that may be wrong: one success and one failure.
WEAK_STRENGTH = 2.0

#: Least curvature of the prior counted in the Laplace information (a mixture's valley has
#: none).
_MIN_CURVATURE = 1e-6

#: Where a free cell the expert calls impossible starts the ascent.
_START_P = 0.05

#: Logits are kept within +-_LOGIT_LIMIT (p within 1e-13 of 0 or 1).
_LOGIT_LIMIT = 30.0

#: L-BFGS settings: iterations, remembered steps, relative improvement that ends the ascent.
_ITERATIONS = 300
_MEMORY = 12
_TOLERANCE = 1e-10

#: Elements per block of the Gauss-Newton information (8 MB of float64).
_BLOCK_ELEMENTS = 1 << 20


@dataclass(frozen=True, slots=True)
class BestChains:
    """V_r and its argmax for r = 1..steps.

    Value (M, N, N), axes object, state, goal, and moves (steps, M, N, N): moves[r - 1, m, i, f]
    is the first grasp of a best chain of at most r moves from i to f (i itself when a shorter
    chain is as good: the hold).
    """

    value: NDArray[np.float64]
    moves: NDArray[np.int64]


def best_chains(success: NDArray[np.floating], steps: int) -> BestChains:
    """V_steps (as `mdp.reach_values`) with the first move of every best chain.

    Given P (M, N, N) with P[m, i, i] = 1; ties go to the hold, then to the lowest grasp index.
    """
    n_objects, n, _ = success.shape
    value = np.broadcast_to(np.eye(n), (n_objects, n, n)).copy()
    moves = np.empty((steps, n_objects, n, n), dtype=np.int64)
    diagonal = np.arange(n)
    for r in range(steps):
        # candidate[m, i, j, f] = P[m, i, j] V_r[m, j, f]
        candidate = success[:, :, :, None] * value[:, None, :, :]
        best = candidate.argmax(axis=2)
        top = np.take_along_axis(candidate, best[:, :, None, :], axis=2)[:, :, 0, :]
        hold = candidate[:, diagonal, diagonal, :] >= top
        moves[r] = np.where(hold, diagonal[None, :, None], best)
        value = top
    return BestChains(value=value, moves=moves)


def chain_sums(chains: BestChains, weight: NDArray[np.floating]) -> NDArray[np.float64]:
    """Weights pushed back along best chains: C[m, k, l] sums those whose chain takes k -> l.

    Given weights (M, N, N), axes object, state, goal, return C (M, N, N), axes object, from, to:
    C[m, k, l] = the sum of weight[m, j, f] over the (j, f) whose best chain of at most `steps`
    moves (`best_chains`) takes k -> l (d log V / d log p pushed back).
    """
    steps, n_objects, n, _ = chains.moves.shape
    m, here, goal = np.meshgrid(np.arange(n_objects), np.arange(n), np.arange(n), indexing="ij")
    flat_weight = np.asarray(weight, dtype=np.float64).ravel()
    total = np.zeros(n_objects * n * n)
    for r in range(steps, 0, -1):
        there = chains.moves[r - 1][m, here, goal]
        moved = (there != here).ravel()
        cells = ((m * n + here) * n + there).ravel()
        total += np.bincount(cells[moved], weights=flat_weight[moved], minlength=total.size)
        here = there
    return total.reshape(n_objects, n, n)


def start_counts(counts: NDArray[np.integer]) -> NDArray[np.int64]:
    """S (M, N, N): how many whole demonstrations started at each grasp, per object and goal.

    Given counts N (M, N, N, N), axes object, state, goal, action; S's axes are object, start, goal
    (module docstring; 0 at the goal).
    """
    counts = np.asarray(counts, dtype=np.int64)
    leaving = counts.sum(axis=3)
    entering = np.swapaxes(counts.sum(axis=1), 1, 2)  # [m, j, f] = sum_k N[m, k, f, j]
    starts = leaving - entering
    n = counts.shape[1]
    starts[:, np.arange(n), np.arange(n)] = 0
    return np.maximum(starts, 0)


def choice_weights(
    success: NDArray[np.floating], value: NDArray[np.floating]
) -> NDArray[np.float64]:
    """The weights w_ijf = p_ij V(j, f) for j != i and i != f, else 0 (eq. 16 before normalising).

    w is (M, N, N, N), axes object, state, goal, action.
    """
    n = success.shape[1]
    moves = np.array(success, dtype=np.float64)
    moves[:, np.arange(n), np.arange(n)] = 0.0
    weights = moves[:, :, None, :] * np.swapaxes(value, 1, 2)[:, None, :, :]
    weights[:, np.arange(n), np.arange(n), :] = 0.0
    return weights


@dataclass(frozen=True, slots=True)
class SuccessPrior:
    """The prior of every free p_ij, as a density of theta = logit p.

    With probability 1 - doubt the expert is right, Beta(s P, s (1 - P)); with probability doubt
    the class may be wrong, Beta(w P, w (1 - P)) with w = WEAK_STRENGTH; where P = 0 (a move the
    expert calls impossible that subjects made) the class says nothing, Beta(1, 1). Both
    components peak at P, so without demonstrations the MAP is the expert's P. doubt = 0 is the
    robot's prior (`robot.success_posterior`).
    """

    strength: float = DEFAULT_INFERENCE_PRIOR_STRENGTH
    doubt: float = DEFAULT_EXPERT_DOUBT

    def __post_init__(self) -> None:
        if not self.strength > 0:
            raise ValueError("inference prior strength must be > 0")
        if not 0.0 <= self.doubt < 1.0:
            raise ValueError("expert doubt must lie in [0, 1)")

    def terms(
        self, p: NDArray[np.float64], expert: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The log prior density of theta, its slope and minus its curvature in theta, each (K,).

        Given p (K,) in (0, 1) and the expert's P (K,).
        """
        classed = expert > 0
        weak = _beta_terms(p, np.where(classed, expert, 0.5), WEAK_STRENGTH)
        strong = _beta_terms(p, np.where(classed, expert, 0.5), self.strength)
        with np.errstate(divide="ignore"):
            first = np.where(classed, np.log1p(-self.doubt), -np.inf) + strong[0]
            second = np.where(classed, np.log(self.doubt), 0.0) + weak[0]
        total = np.logaddexp(first, second)
        r1 = np.exp(first - total)
        r2 = 1.0 - r1
        slope = r1 * strong[1] + r2 * weak[1]
        curvature = r1 * strong[2] + r2 * weak[2] - r1 * r2 * (strong[1] - weak[1]) ** 2
        return total, slope, curvature


def _beta_terms(
    p: NDArray[np.float64], mean: NDArray[np.float64], strength: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The Beta(s m, s (1 - m)) log density of theta = logit p, its slope and minus its curvature.

    The slope is s (m - p) and minus the curvature s p (1 - p), each (K,).
    """
    alpha, beta = strength * mean, strength * (1.0 - mean)
    log_density = alpha * np.log(p) + beta * np.log1p(-p) - _log_beta(alpha, beta)
    return log_density, strength * (mean - p), strength * p * (1.0 - p)


def _log_beta(alpha: NDArray[np.float64], beta: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln B(alpha, beta) elementwise."""
    lgamma = np.vectorize(math.lgamma, otypes=[np.float64])
    return lgamma(alpha) + lgamma(beta) - lgamma(alpha + beta)


@dataclass(frozen=True, slots=True)
class DemonstrationData:
    """What the inference reads of the demonstrations of every object.

    Counts N (M, N, N, N) and starts S (M, N, N) (`start_counts`).
    """

    counts: NDArray[np.float64]
    starts: NDArray[np.float64]

    @classmethod
    def of(cls, counts: NDArray[np.integer]) -> DemonstrationData:
        """The data of counts of whole demonstrations."""
        return cls(np.asarray(counts, dtype=np.float64),
                   start_counts(counts).astype(np.float64))


@dataclass(frozen=True, slots=True)
class _Evaluation:
    """The log posterior and its gradient in theta (M, N, N), with what they were built from."""

    log_posterior: float
    gradient: NDArray[np.float64]
    success: NDArray[np.float64]
    chains: BestChains
    q: NDArray[np.float64]


def _success_of(
    theta: NDArray[np.float64], free: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """P (M, N, N) of logits on the free cells: sigmoid(theta) there, 0 elsewhere, 1 on holds."""
    n = free.shape[1]
    success = np.where(free, 1.0 / (1.0 + np.exp(-theta)), 0.0)
    success[:, np.arange(n), np.arange(n)] = 1.0
    return success


def _evaluate(
    theta: NDArray[np.float64], free: NDArray[np.bool_], expert: NDArray[np.float64],
    data: DemonstrationData, horizon: int, prior: SuccessPrior,
) -> _Evaluation:
    """The module docstring's log posterior and its gradient in theta (0 off the free cells)."""
    success = _success_of(theta, free)
    chains = best_chains(success, horizon - 1)
    weights = choice_weights(success, chains.value)
    totals = weights.sum(axis=3, keepdims=True)
    q = np.divide(weights, totals, out=np.zeros_like(weights), where=totals > 0)
    counts = data.counts
    observed = counts > 0
    log_likelihood = float(np.sum(counts[observed] * np.log(q[observed])))
    # Rejection: R_r = e_f + Q R_{r-1} per goal; its gradient in q by the adjoint recursion.
    n = success.shape[1]
    at_goal = np.broadcast_to(np.eye(n), success.shape)
    reach = [at_goal]
    for _ in range(horizon):
        reach.append(at_goal + np.einsum("mifj,mjf->mif", q, reach[-1]))
    started = data.starts > 0
    log_likelihood -= float(np.sum(data.starts[started] * np.log(reach[-1][started])))
    adjoint = np.divide(data.starts, reach[-1], out=np.zeros_like(data.starts), where=started)
    rejection = np.zeros_like(q)
    for r in range(horizon, 0, -1):
        rejection += adjoint[:, :, :, None] * np.swapaxes(reach[r - 1], 1, 2)[:, None, :, :]
        adjoint = np.einsum("mif,mifj->mjf", adjoint, q)
    # A = dF / d log w for F = sum N log q - sum S log R.
    row_counts = counts.sum(axis=3, keepdims=True)
    centred = rejection - np.sum(q * rejection, axis=3, keepdims=True)
    a = counts - row_counts * q - q * centred
    a[weights <= 0] = 0.0
    by_log_p = a.sum(axis=2) + chain_sums(chains, a.sum(axis=1).transpose(0, 2, 1))
    p = np.where(free, success, 0.0)
    log_prior, prior_slope, _ = prior.terms(p[free], expert[free])
    gradient = np.zeros_like(p)
    gradient[free] = (1.0 - p[free]) * by_log_p[free] + prior_slope
    return _Evaluation(log_posterior=log_likelihood + float(log_prior.sum()), gradient=gradient,
                       success=success, chains=chains, q=q)


def log_posterior(
    success: NDArray[np.floating], free: NDArray[np.bool_], expert: NDArray[np.floating],
    data: DemonstrationData, horizon: int, prior: SuccessPrior = SuccessPrior(),
) -> tuple[float, NDArray[np.float64]]:
    """The log posterior (up to a constant) and its gradient in theta = logit p (M, N, N).

    Given p (M, N, N) in (0, 1) on the free cells; the posterior is the module docstring's.
    """
    p = np.clip(np.asarray(success, dtype=np.float64), 1e-300, 1.0 - 1e-16)
    theta = np.where(free, np.log(p) - np.log1p(-p), 0.0)
    found = _evaluate(theta, free, np.asarray(expert, dtype=np.float64), data, horizon, prior)
    return found.log_posterior, found.gradient


@dataclass(frozen=True, slots=True)
class SuccessInference:
    """The inferred p per object and transition with its uncertainty, all (M, N, N).

    Axes object, from, to: p (the MAP; holds 1, cells that are not free 0), free (inferred, rather
    than fixed at 0), logit_sd (the Laplace standard deviation of logit p on the free cells, 0
    elsewhere), and the ascent's iterations and final log posterior.
    """

    p: NDArray[np.float64]
    free: NDArray[np.bool_]
    logit_sd: NDArray[np.float64]
    iterations: int
    log_posterior: float

    def interval(self, z: float = 1.96) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The (low, high) bounds (M, N, N) of p at +- z standard deviations of its logit.

        A 95 % interval for z = 1.96; the point p itself where not free.
        """
        theta = _logit(self.p)
        low = np.where(self.free, _sigmoid(theta - z * self.logit_sd), self.p)
        high = np.where(self.free, _sigmoid(theta + z * self.logit_sd), self.p)
        return low, high

    def disagrees(self, expert: NDArray[np.floating], z: float = 1.96) -> NDArray[np.bool_]:
        """(M, N, N) bool: free cells whose expert value lies outside the interval."""
        low, high = self.interval(z)
        expert = np.asarray(expert, dtype=np.float64)
        return self.free & ((expert < low) | (expert > high))


def _logit(p: NDArray[np.float64]) -> NDArray[np.float64]:
    clipped = np.clip(p, 1e-300, 1.0 - 1e-16)
    return np.log(clipped) - np.log1p(-clipped)


def _sigmoid(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    return 1.0 / (1.0 + np.exp(-theta))


def free_cells(expert: NDArray[np.floating], counts: NDArray[np.integer]) -> NDArray[np.bool_]:
    """(M, N, N) bool: the transitions the inference estimates.

    The expert's P > 0 or a move some demonstration made (never a hold).
    """
    made = np.asarray(counts).sum(axis=2) > 0
    free = (np.asarray(expert) > 0) | made
    n = free.shape[1]
    free[:, np.arange(n), np.arange(n)] = False
    return free


def infer_success(
    expert: NDArray[np.floating],
    counts: NDArray[np.integer],
    horizon: int,
    prior: SuccessPrior = SuccessPrior(),
    *,
    iterations: int = _ITERATIONS,
) -> SuccessInference:
    """The MAP p (module docstring) with its Laplace uncertainty, from whole demonstrations.

    Given the expert's P (M, N, N) (`mdp.success_tensor`), counts N (M, N, N, N) of whole
    demonstrations, the horizon D and the prior strength s.
    """
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    expert = np.asarray(expert, dtype=np.float64)
    n = expert.shape[1]
    prior_mean = expert.copy()
    prior_mean[:, np.arange(n), np.arange(n)] = 0.0
    free = free_cells(prior_mean, counts)
    data = DemonstrationData.of(counts)
    start = np.where(free, np.maximum(prior_mean, _START_P), 0.5)
    theta0 = _logit(start)[free]

    def objective(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64], _Evaluation]:
        theta = np.zeros(free.shape)
        theta[free] = x
        found = _evaluate(theta, free, prior_mean, data, horizon, prior)
        return -found.log_posterior, -found.gradient[free], found

    x, steps, found = _lbfgs(objective, theta0, iterations)
    p = np.where(free, found.success, 0.0)
    p[:, np.arange(n), np.arange(n)] = 1.0
    sd = _laplace_sd(found, free, prior_mean, data, prior)
    return SuccessInference(p=p, free=free, logit_sd=sd, iterations=steps,
                            log_posterior=found.log_posterior)


def _lbfgs(objective, x0: NDArray[np.float64], iterations: int):  # type: ignore[no-untyped-def]
    """Minimise objective(x) -> (value, gradient, payload) by L-BFGS with an Armijo line search.

    The line search backtracks; return x, the iterations taken and the payload at x.
    """
    x = np.clip(x0, -_LOGIT_LIMIT, _LOGIT_LIMIT)
    value, gradient, payload = objective(x)
    steps_s: list[NDArray[np.float64]] = []
    steps_y: list[NDArray[np.float64]] = []
    taken = 0
    while taken < iterations:
        taken += 1
        direction = -_two_loop(gradient, steps_s, steps_y)
        slope = float(direction @ gradient)
        if slope >= 0:  # not a descent direction: forget the curvature
            steps_s.clear()
            steps_y.clear()
            direction, slope = -gradient, -float(gradient @ gradient)
        if slope == 0.0:
            break
        step = 1.0 if steps_s else min(1.0, 1.0 / max(np.abs(gradient).max(), 1e-12))
        for _ in range(40):
            candidate = np.clip(x + step * direction, -_LOGIT_LIMIT, _LOGIT_LIMIT)
            new_value, new_gradient, new_payload = objective(candidate)
            if np.isfinite(new_value) and new_value <= value + 1e-4 * step * slope:
                break
            step /= 2.0
        else:
            break
        s, y = candidate - x, new_gradient - gradient
        if float(s @ y) > 1e-12:
            steps_s.append(s)
            steps_y.append(y)
            if len(steps_s) > _MEMORY:
                steps_s.pop(0)
                steps_y.pop(0)
        improvement = value - new_value
        x, value, gradient, payload = candidate, new_value, new_gradient, new_payload
        if improvement <= _TOLERANCE * (1.0 + abs(value)):
            break
    return x, taken, payload


def _two_loop(
    gradient: NDArray[np.float64], steps_s: list[NDArray[np.float64]],
    steps_y: list[NDArray[np.float64]],
) -> NDArray[np.float64]:
    """The L-BFGS two-loop recursion: the inverse Hessian estimate times the gradient."""
    direction = gradient.copy()
    alphas = []
    for s, y in zip(reversed(steps_s), reversed(steps_y), strict=True):
        rho = 1.0 / float(y @ s)
        alpha = rho * float(s @ direction)
        direction -= alpha * y
        alphas.append((rho, alpha))
    if steps_s:
        direction *= float(steps_s[-1] @ steps_y[-1]) / float(steps_y[-1] @ steps_y[-1])
    for (s, y), (rho, alpha) in zip(zip(steps_s, steps_y, strict=True), reversed(alphas),
                                    strict=True):
        direction += (alpha - rho * float(y @ direction)) * s
    return direction


def _laplace_sd(
    found: _Evaluation, free: NDArray[np.bool_], expert: NDArray[np.float64],
    data: DemonstrationData, prior: SuccessPrior,
) -> NDArray[np.float64]:
    """The Laplace standard deviation of logit p (M, N, N).

    The root of the diagonal of the inverse of (Gauss-Newton information of the counts + s p (1
    - p)) per object (module docstring).
    """
    n_objects, n, _ = free.shape
    sd = np.zeros(free.shape)
    for m in range(n_objects):
        cells = np.flatnonzero(free[m])
        if not cells.size:
            continue
        column = np.full(n * n, -1, dtype=np.int64)
        column[cells] = np.arange(cells.size)
        p = found.success[m].ravel()[cells]
        information = _count_information(found, m, column, cells.size, data)
        information *= np.outer(1.0 - p, 1.0 - p)
        _, _, curvature = prior.terms(p, expert[m].ravel()[cells])
        information[np.diag_indices(cells.size)] += np.maximum(curvature, _MIN_CURVATURE)
        sd.ravel()[m * n * n + cells] = np.sqrt(np.clip(np.diag(np.linalg.inv(information)),
                                                        0.0, None))
    return sd


def _count_information(
    found: _Evaluation, m: int, column: NDArray[np.int64], size: int, data: DemonstrationData,
) -> NDArray[np.float64]:
    """The Fisher information of object m's count multinomials in log p over its free cells.

    A (size, size) matrix: sum over parent sets of N_if (J^T diag(q) J - (J^T q)(J^T q)^T), J the
    derivative of log w_ifj in log p (1 at the direct move, 1 on the best chain of (j, f)).
    """
    n = found.q.shape[1]
    rows = data.counts[m].sum(axis=2)  # N_if
    states, goals = np.nonzero(rows > 0)
    information = np.zeros((size, size))
    if not states.size:
        return information
    # Each (j, f): the free-cell columns of its best chain (-1 padding).
    steps = found.chains.moves.shape[0]
    here = np.broadcast_to(np.arange(n)[:, None], (n, n)).copy()
    goal = np.broadcast_to(np.arange(n)[None, :], (n, n))
    chain = np.full((n, n, steps), -1, dtype=np.int64)
    for r in range(steps, 0, -1):
        there = found.chains.moves[r - 1, m][here, goal]
        chain[:, :, steps - r] = np.where(there != here, column[here * n + there], -1)
        here = there
    per_block = max(1, _BLOCK_ELEMENTS // max(1, n * size))
    for first in range(0, states.size, per_block):
        i, f = states[first:first + per_block], goals[first:first + per_block]
        q = found.q[m, i, f, :]  # (B, N): the choice at each parent set
        jacobian = np.zeros((i.size, n, size))
        block, action = np.meshgrid(np.arange(i.size), np.arange(n), indexing="ij")
        direct = column[i[:, None] * n + action]
        keep = (direct >= 0) & (q > 0)
        np.add.at(jacobian, (block[keep], action[keep], direct[keep]), 1.0)
        for position in range(steps):
            cells = chain[action, f[:, None], position]
            keep = (cells >= 0) & (q > 0)
            np.add.at(jacobian, (block[keep], action[keep], cells[keep]), 1.0)
        flat = jacobian.reshape(-1, size)
        weight = (rows[i, f][:, None] * q).reshape(-1, 1)  # N_if q_ifj
        information += flat.T @ (weight * flat)
        mean = np.einsum("bj,bjk->bk", q, jacobian)
        information -= mean.T @ (rows[i, f][:, None] * mean)
    return information


def inferred_lab_model(expert: LabModel, prior: SuccessPrior = SuccessPrior()) -> tuple[
        SuccessInference, LabModel]:
    """The inference of p from the expert's demonstrations, and the model planning with it.

    The model's P is the inferred p: its initial policy is q ~ Q*(p) (eqs. 13-16), its plans use the
    inferred p (as `robot.robot_lab_model` does with the robot's).

    Each object's inference is kept with the model (`LabModel.derived`), so a model derived by
    a demonstration re-infers only its object; an object without demonstrations keeps the
    expert's P (its MAP) with the prior's spread, and is not ascended."""
    parts = [expert.derived(m, ("success-inference", prior),
                            lambda m=m: _object_inference(expert, m, prior))
             for m in range(expert.n_objects)]
    inference = SuccessInference(
        p=np.concatenate([part.p for part in parts]),
        free=np.concatenate([part.free for part in parts]),
        logit_sd=np.concatenate([part.logit_sd for part in parts]),
        iterations=sum(part.iterations for part in parts),
        log_posterior=sum(part.log_posterior for part in parts))
    model = build_lab_model(transition_p=inference.p,
                            feasible=np.ones((expert.n_objects, expert.n_grasps), dtype=bool),
                            horizon=expert.horizon, prior_strength=expert.prior_strength)
    return inference, model


def _object_inference(expert: LabModel, object_index: int, prior: SuccessPrior
                      ) -> SuccessInference:
    """The inference (arrays (1, N, N)) of one object of the model from its counts."""
    rows = slice(object_index, object_index + 1)
    counts = object_counts(expert, object_index)[None]
    if counts.any():
        return infer_success(expert.success[rows], counts, expert.horizon, prior)
    n = expert.n_grasps
    p = expert.success[rows].copy()
    free = p > 0
    free[:, np.arange(n), np.arange(n)] = False
    sd = np.zeros(p.shape)
    sd[free] = 1.0 / np.sqrt(np.maximum(prior.terms(p[free], p[free])[2], _MIN_CURVATURE))
    return SuccessInference(p=p, free=free, logit_sd=sd, iterations=0, log_posterior=0.0)
