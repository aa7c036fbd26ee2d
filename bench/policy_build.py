"""Part 1: building the policy for all objects, states and goals (eqs. 13-16, III-A.2).

Ours is the vectorised dynamic programme (`mdp.action_values` + `policy.initial_policy`, and the
lab model of `lab.build_lab_model`, which also stores the plan tables); the baseline is the
paper's procedure as `app.model.baseline` writes it: for every parent set, try every feasible
chain. On the seed model that takes hours, so it is timed on random parent sets and scaled by
their number (every parent set costs the same: N - 1 chain enumerations of fixed size); on a small
model it runs whole. Both give the same policy: asserted on every parent set the baseline ran.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
from numpy.typing import NDArray

from app.model import baseline
from app.model.lab import LabModel, build_lab_model
from app.model.mdp import action_values, success_tensor
from app.model.planning.table import PlanTable
from app.model.policy import DEFAULT_PRIOR_STRENGTH, ParentSetStatus, Policy, initial_policy
from bench.harness import Figure, Report, best_time, megabytes, peak_memory, speedup
from bench.models import LabInput, benchmark_lab, synthetic_lab

SECTION = "policy build"
#: Dense runs whose tensors would pass this many bytes are not run (this machine: 24 GB).
_DENSE_BUDGET = 3e9
_FULL_SIZES = [(n, m) for n in (33, 66, 100) for m in (9, 100, 1000)]
_QUICK_SIZES = [(33, 9), (33, 100), (33, 1000), (66, 9), (66, 100)]


@dataclass(frozen=True, slots=True)
class EnumerationCost:
    """The baseline's measured cost: seconds per parent set and per enumerated chain."""

    per_parent_set: float
    per_chain: float
    parent_sets_timed: int


def run(report: Report, *, quick: bool) -> None:
    """Seed comparison, a whole small comparison, and the scaling curves."""
    lab = benchmark_lab()
    cost = _seed_comparison(report, lab, quick=quick)
    _whole_comparison(report, cost, quick=quick)
    _scaling(report, cost, quick=quick)


def baseline_parent_set(
    success: NDArray[np.float64], m: int, i: int, f: int, horizon: int
) -> tuple[NDArray[np.float64], int]:
    """One parent set exactly as `baseline.initial_policy` does it: Q by chain enumeration
    (`baseline.best_chain_value`), then normalised (eq. 16); returns (q row, status)."""
    n_grasps = success.shape[1]
    value = np.zeros(n_grasps)
    for j in range(n_grasps):
        if j != i:
            value[j] = success[m, i, j] * baseline.best_chain_value(success[m], j, f, horizon - 1)
    total = value.sum()
    if i == f:
        return np.zeros(n_grasps), ParentSetStatus.TERMINAL
    if total == 0:
        return np.zeros(n_grasps), ParentSetStatus.UNREACHABLE
    return value / total, ParentSetStatus.DECIDED


def chains_per_enumeration(n_grasps: int, horizon: int) -> int:
    """Chains `baseline.chains` lists from one grasp to another in at most D - 1 moves."""
    return sum(math.perm(n_grasps - 2, moves - 1) for moves in range(1, horizon))


def enumerated_chains(n_grasps: int, n_objects: int, horizon: int) -> int:
    """Chains the baseline enumerates for a whole lab: every (m, i, f) and move j != i, j != f."""
    calls = n_objects * n_grasps * (n_grasps - 1) * (n_grasps - 1)
    return calls * chains_per_enumeration(n_grasps, horizon)


def vectorised_policy(success: NDArray[np.float64], horizon: int) -> Policy:
    """Ours: the whole policy by dynamic programming (eqs. 13-16)."""
    return initial_policy(action_values(success, horizon))


def build(lab: LabInput) -> LabModel:
    """Ours, as the service builds it: the lab model with its plan tables."""
    return build_lab_model(transition_p=lab.transition_p, feasible=lab.feasible,
                           horizon=lab.horizon, prior_strength=DEFAULT_PRIOR_STRENGTH)


def resident_bytes(model: LabModel) -> int:
    """Bytes of the arrays a lab model keeps (its dense caches excluded: built on demand)."""
    total = sum(getattr(model, name).nbytes for name in (
        "success", "continuation", "prior_status", "prior_strength", "weak_prior"))
    tables: list[PlanTable] = [model.prior_plans, *model.learned_plans.values()]
    total += sum(getattr(t, name).nbytes for t in tables
                 for name in ("goal", "bounds", "chains", "probabilities"))
    total += sum(p.q.nbytes + p.status.nbytes for p in model.learned_slices.values())
    return total + sum(c.nbytes for c in model.observed.values())


def _seed_comparison(report: Report, lab: LabInput, *, quick: bool) -> EnumerationCost:
    """Vectorised build against the enumeration timed on random parent sets of the lab."""
    success = success_tensor(lab.transition_p, lab.feasible)
    horizon = lab.horizon
    vectorised = best_time(lambda: vectorised_policy(success, horizon), repeat=5 if quick else 20)
    policy = vectorised_policy(success, horizon)
    built = best_time(lambda: build(lab), repeat=3 if quick else 10)
    rng = np.random.default_rng(6)
    n_objects, n_grasps = lab.n_objects, lab.n_grasps
    samples = 3 if quick else 12
    timed = []
    for flat in rng.choice(n_objects * n_grasps * n_grasps, size=samples, replace=False):
        m, i, f = np.unravel_index(flat, (n_objects, n_grasps, n_grasps))
        began = time.perf_counter()
        q, status = baseline_parent_set(success, m, i, f, horizon)
        seconds = time.perf_counter() - began
        assert status == policy.status[m, i, f], (m, i, f)
        assert_allclose(policy.q[m, i, f], q, rtol=1e-12, atol=1e-300)
        timed.append(seconds)
    per_parent_set = float(np.mean(timed))
    parent_sets = n_objects * n_grasps * n_grasps
    enumeration = per_parent_set * parent_sets
    calls = (n_grasps - 1) * (n_grasps - 1) / n_grasps  # per parent set, on average
    per_chain = per_parent_set / (calls * chains_per_enumeration(n_grasps, horizon))
    note = (f"baseline timed on {samples} random parent sets of {parent_sets} "
            f"({min(timed):.2f}-{max(timed):.2f} s each), equal policies asserted")
    report.add(Figure(SECTION, f"vectorised q0, {lab.name}", vectorised, enumeration, "s",
                      speedup(enumeration, vectorised), 100.0, note, extrapolated=True))
    report.add(Figure(SECTION, f"lab model (q0 + plan tables), {lab.name}", built, enumeration,
                      "s", speedup(enumeration, built), None,
                      "build_lab_model, as the service builds it", extrapolated=True))
    # A kinder baseline: enumerate once per (object, state, goal) instead of once per move.
    memoised = (per_chain * chains_per_enumeration(n_grasps, horizon)
                * n_objects * n_grasps * (n_grasps - 1))
    report.add(Figure(SECTION, "vectorised q0 vs enumeration memoised per V(j->f)", vectorised,
                      memoised, "s", speedup(memoised, vectorised), None,
                      "the baseline's chains enumerated once per (m, j, f)", extrapolated=True))
    report.series["seed_baseline_seconds_per_parent_set"] = timed
    return EnumerationCost(per_parent_set, per_chain, samples)


def _whole_comparison(report: Report, cost: EnumerationCost, *, quick: bool) -> None:
    """Both procedures on every parent set of a small model: equal, and the ratio unscaled."""
    n_grasps, n_objects = (8, 3) if quick else (10, 3)
    lab = synthetic_lab(n_grasps, n_objects)
    success = success_tensor(lab.transition_p, lab.feasible)
    enumeration = best_time(lambda: baseline.initial_policy(success, lab.horizon), repeat=1)
    vectorised = best_time(lambda: vectorised_policy(success, lab.horizon),
                           repeat=20, number=10)
    q, status = baseline.initial_policy(success, lab.horizon)
    policy = vectorised_policy(success, lab.horizon)
    assert_array_equal(policy.status, status)
    assert_allclose(policy.q, q, rtol=1e-12, atol=1e-300)
    predicted = cost.per_chain * enumerated_chains(n_grasps, n_objects, lab.horizon)
    report.add(Figure(SECTION, f"vectorised q0, whole {lab.name}", vectorised, enumeration, "s",
                      speedup(enumeration, vectorised), None,
                      f"equal on all parent sets; the seed's cost per chain predicts "
                      f"{predicted:.2f} s for this enumeration"))
    report.series["extrapolation_check"] = {"n_grasps": n_grasps, "n_objects": n_objects,
                                            "measured_seconds": enumeration,
                                            "predicted_seconds": predicted}


def _scaling(report: Report, cost: EnumerationCost, *, quick: bool) -> None:
    """Time and peak memory of the vectorised build as grasps and objects grow."""
    rows = []
    for n_grasps, n_objects in _QUICK_SIZES if quick else _FULL_SIZES:
        lab = synthetic_lab(n_grasps, n_objects)
        row = _scaling_point(lab, cost, quick=quick)
        rows.append(row)
        dense = ("not run" if row["dense_seconds"] is None else
                 f"{row['dense_seconds']:.3f} s, peak {row['dense_peak_mb']:.0f} MB")
        print(f"  [scaling] N={n_grasps:<4} M={n_objects:<5} dense q0: {dense}; lab model: "
              f"{row['lab_seconds']:.3f} s, peak {row['lab_peak_mb']:.0f} MB, keeps "
              f"{row['lab_resident_mb']:.0f} MB; enumeration ~{row['baseline_seconds']:.3g} s",
              flush=True)
    report.series["scaling"] = rows
    largest = next(r for r in rows if (r["n_grasps"], r["n_objects"]) == (33, 1000))
    dense_q = largest["dense_q_mb"]
    report.add(Figure(
        SECTION, "peak memory, lab model build, N=33 M=1000", largest["lab_peak_mb"], dense_q,
        "MB", dense_q / largest["lab_peak_mb"], 1.0,
        f"baseline: one dense float64 q; the dense build peaks at "
        f"{largest['dense_peak_mb']:.0f} MB; the model keeps {largest['lab_resident_mb']:.0f} MB"))
    report.add(Figure(
        SECTION, "lab model build, N=33 M=1000", largest["lab_seconds"],
        largest["baseline_seconds"], "s", speedup(largest["baseline_seconds"],
                                                  largest["lab_seconds"]), None,
        "enumeration from the seed's measured cost per chain", extrapolated=True))


def _scaling_point(lab: LabInput, cost: EnumerationCost, *, quick: bool) -> dict[str, object]:
    """One size: dense build (if it fits), lab model build, and the enumeration's estimate."""
    n, m = lab.n_grasps, lab.n_objects
    dense_q = m * n**3 * 8
    # Large sizes run once, traced: the traced run's time stands (a second run would double
    # the longest part of the benchmark for a figure tracemalloc barely moves).
    repeat = 0 if dense_q > 1e8 or quick and dense_q > 2e7 else 3
    success = success_tensor(lab.transition_p, lab.feasible)
    dense_seconds = dense_peak = None
    if 2 * dense_q <= _DENSE_BUDGET:  # the value tensor and the policy
        dense_peak, dense_seconds, _ = peak_memory(lambda: vectorised_policy(success,
                                                                             lab.horizon))
        if repeat:
            dense_seconds = best_time(lambda: vectorised_policy(success, lab.horizon),
                                      repeat=repeat)
    lab_peak, lab_seconds, model = peak_memory(lambda: build(lab))
    if repeat:
        lab_seconds = best_time(lambda: build(lab), repeat=repeat)
    return {
        "n_grasps": n, "n_objects": m,
        "dense_q_mb": megabytes(dense_q),
        "dense_seconds": dense_seconds,
        "dense_peak_mb": None if dense_peak is None else megabytes(dense_peak),
        "lab_seconds": lab_seconds,
        "lab_peak_mb": megabytes(lab_peak),
        "lab_resident_mb": megabytes(resident_bytes(model)),
        "baseline_seconds": cost.per_chain * enumerated_chains(n, m, lab.horizon),
        "baseline_extrapolated": True,
        "timed_while_tracing": repeat == 0,
    }
