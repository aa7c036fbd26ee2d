"""Micro-benchmarks of the model's core functions (pytest-benchmark).

Outside the test suite on purpose (pytest's testpaths is `tests`): run them with
`.venv/bin/pytest bench/ --benchmark-only`. They time, they never gate anything.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.model.active.entropy import entropies, rank_parent_sets
from app.model.lab import LabModel
from app.model.learning import observations
from app.model.mdp import action_values, reach_values, success_tensor
from app.model.planning.kbest import best_sequences
from app.model.planning.sampling import sample_sequences
from app.model.policy import Policy, initial_policy, posterior_policy
from bench.models import LabInput, benchmark_lab
from bench.planning import decided_queries
from bench.policy_build import build


@pytest.fixture(scope="module")
def lab() -> LabInput:
    return benchmark_lab()


@pytest.fixture(scope="module")
def model(lab: LabInput) -> LabModel:
    return build(lab)


@pytest.fixture(scope="module")
def query(model: LabModel) -> tuple[int, int, int]:
    """A (object, start, goal) with a chain of several moves."""
    return max(decided_queries(model, 500),
               key=lambda q: len(model.plan("initial", *q)[0].grasps))


def test_success_tensor(benchmark, lab: LabInput) -> None:
    benchmark(success_tensor, lab.transition_p, lab.feasible)


def test_reach_values(benchmark, model: LabModel) -> None:
    benchmark(reach_values, model.success, model.horizon - 1)


def test_action_values_and_initial_policy(benchmark, model: LabModel) -> None:
    benchmark(lambda: initial_policy(action_values(model.success, model.horizon)))


def test_build_lab_model(benchmark, lab: LabInput) -> None:
    benchmark(build, lab)


def test_plan_best_by_lookup(benchmark, model: LabModel, query) -> None:
    m, start, goal = query
    benchmark(model.plan, "initial", m, start, goal, 1)


def test_plan_five_best(benchmark, model: LabModel, query) -> None:
    m, start, goal = query
    benchmark(model.plan, "initial", m, start, goal, 5)


def test_best_sequences_without_table(benchmark, model: LabModel, query) -> None:
    m, start, goal = query
    weights = model.prior.q[m, :, goal, :]
    benchmark(best_sequences, weights, model.success[m], start, goal, model.horizon, 5)


def test_sample_hundred_sequences(benchmark, model: LabModel, query) -> None:
    m, start, goal = query
    rng = np.random.default_rng(0)
    benchmark(sample_sequences, model.prior.q[m, :, goal, :], start, goal, model.horizon, 100,
              rng)


def test_with_one_demonstration(benchmark, model: LabModel, query) -> None:
    m, start, goal = query
    observed = observations(list(model.plan("initial", m, start, goal)[0].grasps),
                            model.horizon)
    benchmark(model.with_observations, m, observed)


def test_posterior_of_one_slice(benchmark, model: LabModel, query) -> None:
    m, _, goal = query
    prior = model.policy_slice("initial", m, goal)
    counts = np.ones(prior.q.shape, dtype=np.int64)
    benchmark(posterior_policy, prior, counts, model.prior_strength[m, :, goal])


def test_entropies_of_whole_policy(benchmark, model: LabModel) -> None:
    benchmark(entropies, model.prior.q)


def test_rank_one_object(benchmark, model: LabModel) -> None:
    prior = model.prior
    benchmark(rank_parent_sets, Policy(prior.q, prior.status), 0)
