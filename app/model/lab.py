"""The whole model of a lab at one moment: MDP, initial and learned policy (II, III).

`build_lab_model` runs the full pipeline once (eqs. 4-17); `with_observations` (and
`with_demonstrations`, a batch's) applies new or retracted demonstrations by recomputing only
the (object, goal) slices they touched (eq. 17 is local to a parent set, and one demonstration
has one object and one goal), so a submission never rebuilds the policy.

Memory is O(M N^2), not O(M N^3): the prior is stored factorised, q0(j | i, f, m) =
P[m, i, j] V_{D-1}[m, j, f] / sum_j' (...) (eqs. 13, 16), and computed for one (object, goal)
slice or one object when asked; the learned policy differs from it only in the slices with
counts (or with h_i = 0), which are stored; planning uses a PlanTable per policy, the prior's
built for every slice at once. The dense (M, N, N, N) tensors `prior`, `learned` and `counts`
are still there for whole-lab exports, built on first use and cached: at M = 1000 objects and
N = 33 grasps each would be 287 MB.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from app.model.active.entropy import RankedParentSets, rank_parent_sets
from app.model.learning import Observation
from app.model.mdp import action_values_from, reach_values, success_tensor
from app.model.planning.kbest import SliceRows, planned_sequences
from app.model.planning.table import PlannedSequence, PlanOrder, PlanTable, plan_table
from app.model.policy import ParentSetStatus, Policy, initial_policy, posterior_policy

PolicyName = Literal["initial", "learned"]

#: Elements of the (objects, N, N, N) blocks the dense and whole-lab passes work on (8 MB).
_BLOCK_ELEMENTS = 1 << 20

#: Slices whose `SliceRows` a model keeps for k-best queries (the rows a query touched, as Python
#: floats, and the continuations its queries listed: measured ~90 kB a slice at N = 33 after
#: k = 5 queries, ~115 kB with k = 12 too; the seed lab has 297 slices); when full, it starts
#: over.
_ROWS_KEPT = 512

SliceKey = tuple[int, int]

T = TypeVar("T")


class LabModel:
    """P (M, N, N), the factorised prior, sparse counts and the learned slices, index-based.

    Construct it with `build_lab_model`, or from dense tensors (success (M, N, N), prior and
    learned Policies (M, N, N, N), counts (M, N, N, N), prior_strength (M, N, N)), e.g. to
    restrict a model to some objects. Attributes (read-only by convention):
    continuation : (M, N, N) V_{D-1}[m, j, f] (axes object, state, goal), or None when the
        model was given a dense prior (its slices are then read from it).
    prior_status : (M, N, N) int8 ParentSetStatus of q0 (axes object, state, goal).
    prior_strength : (M, N, N) h_i per parent set.
    prior_plans : the prior's PlanTable, slice m * N + f for object m and goal f.
    observed : counts N[m, :, f, :] (N, N), axes state, action, of every (object, goal) slice
        with any; learned_slices, learned_plans : the posterior and its PlanTable of every slice
        that differs from the prior (counts, or some decided parent set with h_i = 0).
    weak_prior : (M, N) bool, the slices with a decided parent set whose h_i is 0.
    """

    __slots__ = ("success", "horizon", "continuation", "prior_status", "prior_strength",
                 "prior_plans", "observed", "learned_slices", "learned_plans", "weak_prior",
                 "_prior_cache", "_prior_tables", "_learned_tables", "_prior_rows",
                 "_learned_rows", "_cache", "_object_cache")

    success: NDArray[np.float64]
    horizon: int
    continuation: NDArray[np.float64] | None
    prior_status: NDArray[np.int8]
    prior_strength: NDArray[np.float64]
    prior_plans: PlanTable
    observed: Mapping[SliceKey, NDArray[np.int64]]
    learned_slices: Mapping[SliceKey, Policy]
    learned_plans: Mapping[SliceKey, PlanTable]
    weak_prior: NDArray[np.bool_]
    _prior_cache: dict[str, Policy]
    _prior_tables: dict[tuple[str, int, int], PlanTable]
    _learned_tables: dict[tuple[str, int, int], PlanTable]
    _prior_rows: dict[SliceKey, SliceRows]
    _learned_rows: dict[SliceKey, SliceRows]
    _cache: dict[str, object]
    _object_cache: dict[tuple[int, Hashable], object]

    def __init__(
        self,
        *,
        success: NDArray[np.float64],
        horizon: int,
        prior: Policy,
        counts: NDArray[np.integer],
        prior_strength: NDArray[np.floating],
        learned: Policy,
    ) -> None:
        strength = np.asarray(prior_strength, dtype=np.float64)
        observed = _observed_slices(counts)
        weak_prior = _weak_prior(prior.status, strength)
        learned_slices = {
            (m, f): Policy(learned.q[m, :, f, :].copy(), learned.status[m, :, f].copy())
            for m, f in _differing_slices(observed, weak_prior)
        }
        n = prior.q.shape[1]
        goals = np.tile(np.arange(n), prior.q.shape[0])
        self._assign(
            success=success, horizon=horizon, continuation=None, prior_status=prior.status,
            prior_strength=strength,
            prior_plans=plan_table(_goal_slices(prior.q), np.repeat(success, n, axis=0), goals,
                                   horizon, "likelihood"),
            observed=observed, learned_slices=learned_slices,
            learned_plans=_slices_plans(success, learned_slices, horizon),
            weak_prior=weak_prior, prior_cache={"prior": prior}, prior_tables={},
        )
        self._cache.update(learned=learned, counts=np.asarray(counts, dtype=np.int64))

    def _assign(
        self,
        *,
        success: NDArray[np.float64],
        horizon: int,
        continuation: NDArray[np.float64] | None,
        prior_status: NDArray[np.int8],
        prior_strength: NDArray[np.float64],
        prior_plans: PlanTable,
        observed: Mapping[SliceKey, NDArray[np.int64]],
        learned_slices: Mapping[SliceKey, Policy],
        learned_plans: Mapping[SliceKey, PlanTable],
        weak_prior: NDArray[np.bool_],
        prior_cache: dict[str, Policy],
        prior_tables: dict[tuple[str, int, int], PlanTable],
        learned_tables: dict[tuple[str, int, int], PlanTable] | None = None,
        prior_rows: dict[SliceKey, SliceRows] | None = None,
        learned_rows: dict[SliceKey, SliceRows] | None = None,
        object_cache: dict[tuple[int, Hashable], object] | None = None,
    ) -> None:
        """Set every attribute (the one place that does).

        prior_cache, prior_tables and prior_rows are shared with the models derived from
        this one (the prior does not change); learned_tables and learned_rows are those of
        learned slices this model shares with the one it was derived from, and object_cache
        its `derived` values of objects the derivation did not touch.
        """
        self.success, self.horizon, self.continuation = success, horizon, continuation
        self.prior_status, self.prior_strength, self.prior_plans = (
            prior_status, prior_strength, prior_plans)
        self.observed, self.learned_slices, self.learned_plans = (
            observed, learned_slices, learned_plans)
        self.weak_prior, self._prior_cache, self._cache = weak_prior, prior_cache, {}
        self._prior_tables, self._learned_tables = prior_tables, dict(learned_tables or {})
        self._prior_rows = {} if prior_rows is None else prior_rows
        self._learned_rows = dict(learned_rows or {})
        self._object_cache = dict(object_cache or {})

    @classmethod
    def _from_parts(cls, **parts: object) -> LabModel:
        """A model from its factorised attributes (see `_assign`), bypassing dense input."""
        model = cls.__new__(cls)
        model._assign(**parts)  # type: ignore[arg-type]
        return model

    @property
    def n_objects(self) -> int:
        return int(self.success.shape[0])

    @property
    def n_grasps(self) -> int:
        return int(self.success.shape[1])

    @property
    def prior(self) -> Policy:
        """The dense initial policy q0 (M, N, N, N), built on first use.

        Shared with every model derived from this one by `with_observations`.
        """
        dense = self._prior_cache.get("prior")
        if dense is None:
            dense = self._dense_prior()
            self._prior_cache["prior"] = dense
        return dense

    @property
    def learned(self) -> Policy:
        """The dense learned policy (M, N, N, N) (eq. 17), built on first use."""
        dense = self._cache.get("learned")
        if not isinstance(dense, Policy):
            prior = self.prior
            dense = Policy(prior.q.copy(), prior.status.copy())
            for (m, f), part in self.learned_slices.items():
                dense.q[m, :, f, :] = part.q
                dense.status[m, :, f] = part.status
            self._cache["learned"] = dense
        return dense

    @property
    def counts(self) -> NDArray[np.int64]:
        """The dense counts N (M, N, N, N), axes object, state, goal, action."""
        dense = self._cache.get("counts")
        if not isinstance(dense, np.ndarray):
            n = self.n_grasps
            dense = np.zeros((self.n_objects, n, n, n), dtype=np.int64)
            for (m, f), part in self.observed.items():
                dense[m, :, f, :] = part
            self._cache["counts"] = dense
        return dense

    def derived(self, object_index: int, key: Hashable, build: Callable[[], T]) -> T:
        """`build()`, a value derived from one object's part of the model, computed once and kept.

        Such as the query strategies' beliefs: a model never changes, and the models
        `with_observations` derives for other objects keep it too.
        """
        found = self._object_cache.get((object_index, key))
        if found is None:
            found = self._object_cache[object_index, key] = build()
        return found  # type: ignore[return-value]

    def policy(self, name: PolicyName) -> Policy:
        """The dense initial (expert) or learned (posterior) policy."""
        return self.prior if name == "initial" else self.learned

    def policy_slice(self, name: PolicyName, object_index: int, goal: int) -> Policy:
        """q(j | i, goal, object) as a Policy with q (N, N), axes state, action, and status (N,)."""
        if name == "learned":
            part = self.learned_slices.get((object_index, goal))
            if part is not None:
                return part
        return self._prior_slice(object_index, goal)

    def object_policy(self, name: PolicyName, object_index: int) -> Policy:
        """One object's policy: q (N, N, N), axes state, goal, action, and status (N, N)."""
        if self.continuation is None:
            dense = self.prior
            q, status = dense.q[object_index].copy(), dense.status[object_index].copy()
        else:
            block = slice(object_index, object_index + 1)
            prior = initial_policy(action_values_from(self.success[block],
                                                      self.continuation[block]), overwrite=True)
            q, status = prior.q[0], prior.status[0]
        if name == "learned":
            for f in range(self.n_grasps):
                part = self.learned_slices.get((object_index, f))
                if part is not None:
                    q[:, f, :] = part.q
                    status[:, f] = part.status
        return Policy(q, status)

    def plan(
        self, name: PolicyName, object_index: int, start: int, goal: int, k: int = 1,
        order: PlanOrder = "policy",
    ) -> list[PlannedSequence]:
        """The first k chains start -> goal under the policy in `order` (`planning.best_sequences`).

        The first looked up in the PlanTable, the others found by its bounded search on the
        slice's kept rows.
        """
        table, index = self.plan_table(name, order, object_index, goal)
        if k == 1 and start != goal:
            found = table.best(index, start)
            return [] if found is None else [found]
        return planned_sequences(lambda: self.slice_rows(name, object_index, goal), table, index,
                                 start, goal, k, order)

    def slice_rows(self, name: PolicyName, object_index: int, goal: int) -> SliceRows:
        """The rows of one (object, goal) slice of a policy that k-best queries read, kept.

        The prior's are shared by every model derived from this one: they do not depend on the
        start, and filling them costs a query more than its search.
        """
        key = (object_index, goal)
        learned = name == "learned" and key in self.learned_slices
        kept = self._learned_rows if learned else self._prior_rows
        rows = kept.get(key)
        if rows is None:
            if len(kept) >= _ROWS_KEPT:
                kept.clear()  # one atomic step: safe for the threads that share the model
            rows = kept[key] = SliceRows(self.policy_slice(name, object_index, goal).q,
                                         self.success[object_index])
        return rows

    def plan_table(
        self, name: PolicyName, order: PlanOrder, object_index: int, goal: int
    ) -> tuple[PlanTable, int]:
        """The PlanTable of one (object, goal) slice of a policy in an order, and the slice's index.

        Likelihood tables are built with the model; the others on first use, and kept (the prior's
        shared by every model derived from this one).
        """
        key = (object_index, goal)
        learned = name == "learned" and key in self.learned_slices
        if order == "likelihood":
            if learned:
                return self.learned_plans[key], 0
            return self.prior_plans, object_index * self.n_grasps + goal
        return self.object_plan_tables(name, order, object_index, [goal])[0], 0

    def object_plan_tables(
        self, name: PolicyName, order: PlanOrder, object_index: int,
        goals: Sequence[int] | None = None,
    ) -> list[PlanTable]:
        """The one-slice PlanTables of an object's goals (default: all) in an order but likelihood.

        Those not kept yet are built in one stacked pass (`planning.plan_table`) and kept (the
        prior's shared by every model derived from this one).
        """
        if order == "likelihood":
            raise ValueError("likelihood tables are built with the model: use plan_table")
        goals = range(self.n_grasps) if goals is None else goals

        def kept(goal: int) -> dict[tuple[str, int, int], PlanTable]:
            learned = name == "learned" and (object_index, goal) in self.learned_slices
            return self._learned_tables if learned else self._prior_tables

        missing = [f for f in goals if (order, object_index, f) not in kept(f)]
        if missing:
            weights = np.stack([self.policy_slice(name, object_index, f).q for f in missing])
            stack = plan_table(weights, np.broadcast_to(self.success[object_index],
                                                        weights.shape),
                               np.array(missing), self.horizon, order)
            for index, f in enumerate(missing):
                kept(f)[order, object_index, f] = _one_slice(stack, index)
        return [kept(f)[order, object_index, f] for f in goals]

    def ranked_parent_sets(
        self, name: PolicyName, object_index: int | None = None
    ) -> RankedParentSets:
        """`active.rank_parent_sets` of the policy, one object at a time (O(N^3) memory)."""
        objects = range(self.n_objects) if object_index is None else [object_index]
        parts = []
        for m in objects:
            policy = self.object_policy(name, m)
            part = rank_parent_sets(Policy(policy.q[None], policy.status[None]))
            parts.append((np.full(len(part), m), part))
        merged = {
            column: np.concatenate([getattr(part, column) for _, part in parts])
            for column in ("state", "goal", "normalized_entropy", "entropy", "actions")
        }
        merged["object_index"] = np.concatenate([m for m, _ in parts])
        order = np.lexsort((merged["goal"], merged["state"], merged["object_index"],
                            -merged["entropy"], -merged["normalized_entropy"]))
        return RankedParentSets(**{column: values[order] for column, values in merged.items()})

    def with_observations(
        self, object_index: int, observed: Sequence[Observation], delta: int = 1
    ) -> LabModel:
        """The model after adding (delta=+1) or removing (delta=-1) one demonstration (eq. 17).

        Only the touched (object, goal) slices are recomputed.
        """
        return self.with_demonstrations({object_index: observed}, delta)

    def with_demonstrations(
        self, observed: Mapping[int, Sequence[Observation]], delta: int = 1
    ) -> LabModel:
        """The model after adding (delta=+1) or removing (delta=-1) a batch's observations (eq. 17).

        The observations are given per object index (a batch of demonstrations): each touched
        (object, goal) slice is recomputed once, all of them in one vectorised pass.
        """
        by_slice: defaultdict[SliceKey, list[Observation]] = defaultdict(list)
        for object_index, observations in observed.items():
            for o in observations:
                by_slice[object_index, o.goal].append(o)
        if not by_slice:
            return self
        counts = dict(self.observed)
        n = self.n_grasps
        for key, group in by_slice.items():
            part = counts[key].copy() if key in counts else np.zeros((n, n), dtype=np.int64)
            for o in group:
                part[o.state, o.action] += delta
            if np.any(part < 0):
                raise ValueError("removing observations that were never added")
            if part.any():
                counts[key] = part
            else:
                counts.pop(key, None)
        learned_slices = dict(self.learned_slices)
        learned_plans = dict(self.learned_plans)
        touched = set(by_slice)
        objects = {m for m, _ in touched}
        _update_learned(self, list(by_slice), counts, learned_slices, learned_plans)
        return LabModel._from_parts(
            success=self.success, horizon=self.horizon, continuation=self.continuation,
            prior_status=self.prior_status, prior_strength=self.prior_strength,
            prior_plans=self.prior_plans, observed=counts, learned_slices=learned_slices,
            learned_plans=learned_plans, weak_prior=self.weak_prior,
            prior_cache=self._prior_cache, prior_tables=self._prior_tables,
            # Tables of the slices these demonstrations did not touch stay valid.
            learned_tables={key: table for key, table in self._learned_tables.items()
                            if (key[1], key[2]) not in touched},
            prior_rows=self._prior_rows,
            learned_rows={key: rows for key, rows in self._learned_rows.items()
                          if key not in touched},
            object_cache={key: value for key, value in self._object_cache.items()
                          if key[0] not in objects},
        )

    def _prior_slice(self, object_index: int, goal: int) -> Policy:
        """q0 of one (object, goal) slice from P and V (eq. 16), or from the dense prior."""
        status = self.prior_status[object_index, :, goal]
        if self.continuation is None:
            return Policy(self.prior.q[object_index, :, goal, :].copy(), status)
        weights = self.success[object_index] * self.continuation[object_index, :, goal]
        weights.flat[:: self.n_grasps + 1] = 0.0  # no holds
        weights[goal] = 0.0  # the goal is terminal
        # Rows without any weight stay zero: exactly the parent sets prior_status calls
        # UNREACHABLE (plain array operations: this runs on every k-best query).
        totals = weights.sum(axis=1)
        totals[totals == 0.0] = 1.0
        weights /= totals[:, None]
        return Policy(weights, status)

    def _dense_prior(self) -> Policy:
        """q0 for the whole lab, one block of objects at a time (peak: the result + a block)."""
        assert self.continuation is not None  # else the dense prior was given and cached
        n_objects, n = self.n_objects, self.n_grasps
        q = np.empty((n_objects, n, n, n), dtype=np.float64)
        status = np.empty((n_objects, n, n), dtype=np.int8)
        for block in _object_blocks(n_objects, n):
            part = initial_policy(action_values_from(self.success[block],
                                                     self.continuation[block]), overwrite=True)
            q[block], status[block] = part.q, part.status
        return Policy(q, status)


def _object_blocks(n_objects: int, n_grasps: int) -> list[slice]:
    """Slices of objects whose (objects, N, N, N) tensors fit in _BLOCK_ELEMENTS."""
    size = max(1, _BLOCK_ELEMENTS // n_grasps**3)
    return [slice(first, first + size) for first in range(0, n_objects, size)]


def _goal_slices(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, N, N, N) axes object, state, goal, action -> (M * N, N, N) slices m * N + f."""
    n_objects, n = q.shape[:2]
    return q.transpose(0, 2, 1, 3).reshape(n_objects * n, n, n)


def _observed_slices(counts: NDArray[np.integer]) -> dict[SliceKey, NDArray[np.int64]]:
    """The (object, goal) slices of dense counts (M, N, N, N) that have any observation."""
    return {(int(m), int(f)): counts[m, :, f, :].astype(np.int64)
            for m, f in zip(*np.nonzero(np.any(counts, axis=(1, 3))), strict=True)}


def _weak_prior(status: NDArray[np.int8], strength: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(M, N) slices with a decided parent set whose prior strength h_i is 0."""
    return np.any((status == ParentSetStatus.DECIDED) & (strength == 0), axis=1)


def _differing_slices(
    observed: Mapping[SliceKey, NDArray[np.int64]], weak_prior: NDArray[np.bool_]
) -> list[SliceKey]:
    """The slices whose learned policy is not the prior: counts, or a zero h_i (eq. 17)."""
    weak = {(int(m), int(f)) for m, f in zip(*np.nonzero(weak_prior), strict=True)}
    return sorted(set(observed) | weak)


def _slices_plans(
    success: NDArray[np.float64], parts: Mapping[SliceKey, Policy], horizon: int
) -> dict[SliceKey, PlanTable]:
    """The PlanTable of each (object, goal) slice of a policy, built as one stack; each a view.

    One vectorised pass however many slices a batch of demonstrations touched.
    """
    if not parts:
        return {}
    keys = list(parts)
    table = plan_table(np.stack([parts[key].q for key in keys]),
                       success[[m for m, _ in keys]], np.array([f for _, f in keys]), horizon,
                       "likelihood")
    return {key: _one_slice(table, index) for index, key in enumerate(keys)}


def _update_learned(
    model: LabModel,
    keys: Sequence[SliceKey],
    counts: Mapping[SliceKey, NDArray[np.int64]],
    learned_slices: dict[SliceKey, Policy],
    learned_plans: dict[SliceKey, PlanTable],
) -> None:
    """Recompute the posterior (eq. 17) and the PlanTable of the given slices, in place.

    The posterior of all of them as one stack, as their PlanTables.
    """
    n = model.n_grasps
    live = []
    for key in keys:
        if key in counts or model.weak_prior[key]:
            live.append(key)
        else:
            learned_slices.pop(key, None)
            learned_plans.pop(key, None)
    if not live:
        return
    priors = [model._prior_slice(m, f) for m, f in live]
    posterior = posterior_policy(
        Policy(np.stack([p.q for p in priors]), np.stack([p.status for p in priors])),
        np.stack([counts.get(key, np.zeros((n, n), dtype=np.int64)) for key in live]),
        np.stack([model.prior_strength[m, :, f] for m, f in live]))
    parts = {key: Policy(posterior.q[index], posterior.status[index])
             for index, key in enumerate(live)}
    learned_slices.update(parts)
    learned_plans.update(_slices_plans(model.success, parts, model.horizon))


def _prior_plans(
    success: NDArray[np.float64], continuation: NDArray[np.float64], horizon: int
) -> tuple[PlanTable, NDArray[np.int8]]:
    """The prior's PlanTable over every (object, goal) slice, index m * N + f, and q0's status.

    Built one block of objects at a time (the dense q0 is never whole).
    """
    n_objects, n = success.shape[:2]
    tables, statuses = [], []
    for block in _object_blocks(n_objects, n):
        prior = initial_policy(action_values_from(success[block], continuation[block]),
                               overwrite=True)
        count = prior.q.shape[0]
        tables.append(plan_table(_goal_slices(prior.q), np.repeat(success[block], n, axis=0),
                                 np.tile(np.arange(n), count), horizon, "likelihood"))
        statuses.append(prior.status)
    table = PlanTable(*(np.concatenate([getattr(t, name) for t in tables])
                        for name in ("goal", "bounds", "chains", "probabilities")))
    return table, np.concatenate(statuses)


def _one_slice(table: PlanTable, index: int) -> PlanTable:
    """Slice `index` of a stacked PlanTable as a PlanTable of its own (views, no copies)."""
    part = slice(index, index + 1)
    return PlanTable(goal=table.goal[part], bounds=table.bounds[part], chains=table.chains[part],
                     probabilities=table.probabilities[part])


def build_lab_model(
    *,
    transition_p: NDArray[np.floating],
    feasible: NDArray[np.bool_],
    horizon: int,
    prior_strength: float | NDArray[np.floating],
    counts: NDArray[np.integer] | None = None,
) -> LabModel:
    """The model from expert p (N, N) or (M, N, N), feasibility (M, N), D, h_i and counts."""
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    success = success_tensor(transition_p, feasible)
    n_objects, n = success.shape[:2]
    continuation = reach_values(success, horizon - 1)
    prior_plans, prior_status = _prior_plans(success, continuation, horizon)
    strength = np.broadcast_to(
        np.asarray(prior_strength, dtype=np.float64), prior_status.shape
    ).copy()
    if np.any(strength < 0):
        raise ValueError("prior strength must be >= 0")
    observed: dict[SliceKey, NDArray[np.int64]] = {}
    if counts is not None:
        counts = np.asarray(counts)
        if counts.shape != (n_objects, n, n, n):
            raise ValueError(f"counts must have shape {(n_objects, n, n, n)}, got {counts.shape}")
        if np.any(counts < 0):
            raise ValueError("counts must be >= 0")
        observed = _observed_slices(counts)
    weak_prior = _weak_prior(prior_status, strength)
    learned_slices: dict[SliceKey, Policy] = {}
    learned_plans: dict[SliceKey, PlanTable] = {}
    model = LabModel._from_parts(
        success=success, horizon=horizon, continuation=continuation, prior_status=prior_status,
        prior_strength=strength, prior_plans=prior_plans, observed=observed,
        learned_slices=learned_slices, learned_plans=learned_plans, weak_prior=weak_prior,
        prior_cache={}, prior_tables={},
    )
    _update_learned(model, _differing_slices(observed, weak_prior), observed, learned_slices,
                    learned_plans)
    return model
