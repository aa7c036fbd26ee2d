"""Simulated demonstrators and the learning loop: answers, targets, curves."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from app.model.active.scores import object_plans
from app.model.active.strategies import strategy
from app.model.experiments.simulation import (
    KL_FLOOR,
    LearningCurves,
    PopulationSettings,
    UnanswerableQuery,
    add_novel_transitions,
    answer_policy,
    demonstrate,
    human_population,
    kl_divergence,
    perturb_policy,
    population_target,
    reach_probability,
    run_learning_loop,
    score_policy,
)
from app.model.lab import build_lab_model
from app.model.learning import observations
from app.model.planning.measures import plan_measures, truth_ratios
from app.model.policy import ParentSetStatus, Policy

_P = arrays(np.float64, (4, 4), elements=st.sampled_from([0.0, 0.2, 0.8, 1.0]))


def _model(p: np.ndarray, horizon: int = 3, n_objects: int = 1):
    return build_lab_model(transition_p=p, feasible=np.ones((n_objects, p.shape[-1]), dtype=bool),
                           horizon=horizon, prior_strength=30.0)


def _walks(q: np.ndarray, start: int, goal: int, moves: int):
    """Every walk of q[., goal, .] from start that stops at the goal or after `moves` moves,
    with its probability."""
    if start == goal or moves == 0:
        yield (start,), 1.0
        return
    for j in np.flatnonzero(q[start, goal]):
        for rest, probability in _walks(q, int(j), goal, moves - 1):
            yield (start, *rest), q[start, goal, j] * probability


def test_perturbed_policy_keeps_support_status_and_sums_to_one() -> None:
    model = _model(np.random.default_rng(0).choice([0.0, 0.2, 0.8], (5, 5)), n_objects=2)
    noisy = perturb_policy(model.prior, 5.0, np.random.default_rng(1))
    assert_array_equal(noisy.status, model.prior.status)
    assert_array_equal(noisy.q > 0, model.prior.q > 0)
    assert_allclose(noisy.q.sum(axis=-1), model.prior.decided.astype(float))
    assert not np.allclose(noisy.q, model.prior.q)


def test_perturbation_is_dirichlet_around_the_base() -> None:
    model = _model(np.full((4, 4), 0.8))
    rng = np.random.default_rng(2)
    draws = np.array([perturb_policy(model.prior, 10.0, rng).q for _ in range(400)])
    base = model.prior.q
    # Dir(c q0): mean q0, variance q0 (1 - q0) / (c + 1).
    assert_allclose(draws.mean(axis=0), base, atol=0.02)
    assert_allclose(draws.var(axis=0), base * (1 - base) / 11, atol=0.01)
    assert_allclose(perturb_policy(model.prior, 1e8, rng).q, base, atol=1e-3)


def test_novel_transitions_use_moves_the_expert_called_impossible() -> None:
    p = np.array([[0, 0.8, 0, 0], [0, 0, 0.8, 0.8], [0, 0, 0, 0.8], [0.8, 0.8, 0.8, 0]])
    model = _model(p)
    novel = add_novel_transitions(model.prior, model.success, 1.0, 0.3, np.random.default_rng(0))
    changed = np.any(novel.q != model.prior.q, axis=-1)
    assert changed.any()
    m, i, f = np.nonzero(changed)
    for state, goal in zip(i, f, strict=True):
        moved = np.flatnonzero((novel.q[0, state, goal] > 0) & (model.prior.q[0, state, goal] == 0))
        assert len(moved) == 1
        j = moved[0]
        assert model.success[0, state, j] == 0 and j != state
        assert j == goal or model.prior.decided[0, j, goal]
        assert_allclose(novel.q[0, state, goal, j], 0.3)
    assert_allclose(novel.q.sum(axis=-1), model.prior.decided.astype(float))
    unchanged = add_novel_transitions(model.prior, model.success, 0.0, 0.3,
                                      np.random.default_rng(0))
    assert_array_equal(unchanged.q, model.prior.q)


def test_subjects_vary_around_the_shared_habits() -> None:
    model = _model(np.full((4, 4), 0.8))
    people = human_population(model.prior, model.success, 3, np.random.default_rng(3),
                              PopulationSettings(concentration=20.0, subject_concentration=1e7))
    assert len(people.subjects) == 3
    for subject in people.subjects:
        assert_allclose(subject.q, people.shared.q, atol=1e-2)
        assert not np.array_equal(subject.q, people.shared.q)
    with pytest.raises(ValueError):
        human_population(model.prior, model.success, 0, np.random.default_rng(0))


@settings(max_examples=40, deadline=None)
@given(_P, st.integers(1, 3))
def test_reach_probability_and_answer_policy_equal_walk_enumeration(p, horizon) -> None:
    model = _model(p, horizon)
    q = perturb_policy(model.prior, 3.0, np.random.default_rng(0)).q
    reach = reach_probability(q, horizon)[0]
    answers = answer_policy(Policy(q, model.prior.status), horizon)
    for start, goal in itertools.product(range(4), repeat=2):
        walks = list(_walks(q[0], start, goal, horizon))
        reached = [(w, pr) for w, pr in walks if w[-1] == goal]
        total = sum(pr for _, pr in reached)
        assert_allclose(reach[start, goal], total, atol=1e-12)
        if start == goal:
            assert answers.status[0, start, goal] == ParentSetStatus.TERMINAL
        elif total > 0:
            first = np.zeros(4)
            for w, pr in reached:
                first[w[1]] += pr / total
            assert_allclose(answers.q[0, start, goal], first, atol=1e-12)
        else:
            assert answers.status[0, start, goal] == ParentSetStatus.UNREACHABLE


def test_a_recorded_answer_is_a_valid_demonstration_from_start_to_goal() -> None:
    model = _model(np.random.default_rng(4).choice([0.0, 0.2, 0.8], (6, 6)), horizon=4)
    people = human_population(model.prior, model.success, 2, np.random.default_rng(5))
    rng = np.random.default_rng(6)
    for state, goal in np.argwhere(model.prior.decided[0]):
        for subject in people.subjects:
            grasps = demonstrate(subject, 0, int(state), int(goal), 4, rng)
            assert grasps[0] == state and grasps[-1] == goal
            assert len(observations(grasps, 4)) == len(grasps) - 1


def test_answers_follow_the_answer_policy() -> None:
    q = np.zeros((1, 4, 4, 4))
    q[0, 0, 3] = [0, 0.5, 0.2, 0.3]
    q[0, 1, 3] = [0.6, 0, 0, 0.4]
    q[0, 2, 3] = [0, 0.1, 0, 0.9]
    status = np.full((1, 4, 4), ParentSetStatus.UNREACHABLE, dtype=np.int8)
    status[0, [0, 1, 2], 3] = ParentSetStatus.DECIDED
    status[0, np.arange(4), np.arange(4)] = ParentSetStatus.TERMINAL
    subject = Policy(q, status)
    # Kept walks within 2 moves: 0-1-3 (0.5 * 0.4), 0-2-3 (0.2 * 0.9), 0-3 (0.3).
    expected = np.array([0, 0.2, 0.18, 0.3]) / 0.68
    assert_allclose(answer_policy(subject, 2).q[0, 0, 3], expected)
    rng = np.random.default_rng(8)
    answers = [demonstrate(subject, 0, 0, 3, 2, rng) for _ in range(4000)]
    first = np.bincount([grasps[1] for grasps in answers], minlength=4)
    assert_allclose(first / 4000, expected, atol=0.03)


def test_a_query_nobody_can_answer_is_refused() -> None:
    p = np.array([[0, 0.8, 0], [0, 0, 0], [0, 0, 0]])
    model = _model(p)
    with pytest.raises(UnanswerableQuery):
        demonstrate(model.prior, 0, 0, 2, 3, np.random.default_rng(0))


def test_population_target_averages_subject_answers() -> None:
    model = _model(np.full((4, 4), 0.8))
    people = human_population(model.prior, model.success, 3, np.random.default_rng(9))
    target = population_target(people, 3)
    expected = np.mean([answer_policy(s, 3).q for s in people.subjects], axis=0)
    assert_allclose(target.q, expected)
    assert_array_equal(target.status, model.prior.status)


def test_kl_divergence_hand_solved_and_floored() -> None:
    assert_allclose(kl_divergence(np.array([0.5, 0.5]), np.array([0.25, 0.75])),
                    0.5 * np.log(2) + 0.5 * np.log(2 / 3))
    assert_allclose(kl_divergence(np.array([0.5, 0.5, 0.0]), np.array([1.0, 0.0, 0.0])),
                    0.5 * np.log(0.5) + 0.5 * np.log(0.5 / KL_FLOOR))


def test_a_policy_scored_against_itself_is_perfect() -> None:
    model = _model(np.random.default_rng(10).choice([0.2, 0.8], (5, 5)))
    rows = Policy(model.prior.q[0], model.prior.status[0])
    starts, goals = np.nonzero(rows.decided)
    chains = object_plans(model, 0)[goals, starts]
    measures = plan_measures(chains, goals, truth_ratios(rows))
    score = score_policy(rows, rows, measures)
    assert score.kl == 0.0 and score.missing_mass == 0.0
    assert score.plan_agreement == 1.0 and score.plan_regret == 0.0


def test_demonstrations_to_reach_interpolates_the_seed_mean() -> None:
    kl = np.array([[[1.0, 0.6, 0.2]], [[1.0, 0.9, 0.8]]])
    zero = np.zeros_like(kl)
    curves = LearningCurves(0, ("a", "b"), np.array([0, 10, 20]), kl, zero, kl[::-1], zero,
                            zero, zero, zero, zero, {})
    assert curves.demonstrations_to_reach(0.4) == {"a": 15.0, "b": None}
    assert curves.demonstrations_to_reach(1.0) == {"a": 0.0, "b": 0.0}
    # plan_regret holds the curves swapped: "a" falls 1.0, 0.9, 0.8 and "b" 1.0, 0.6, 0.2.
    assert curves.demonstrations_to_reach(0.85, "plan_regret") == {
        "a": pytest.approx(15.0), "b": pytest.approx(3.75)}


def _loop(model, names, budget, seeds, seed=0, **kwargs):
    return run_learning_loop(model, object_index=0,
                             strategies=[strategy(n, batch=4) for n in names], budget=budget,
                             subjects=2, seeds=seeds, rng=np.random.default_rng(seed), **kwargs)


_SMALL = np.array([[0, 0.8, 0.2, 0.8, 0.2], [0.8, 0, 0.8, 0.2, 0.8], [0.2, 0.8, 0, 0.8, 0.2],
                   [0.8, 0.2, 0.8, 0, 0.8], [0.8, 0.8, 0.2, 0.8, 0]])


def test_learning_curves_have_one_row_per_strategy_seed_and_checkpoint() -> None:
    model = _model(_SMALL)
    seen = []
    curves = _loop(model, ["entropy", "random", "batch-expected-kl"], 25, 2,
                   checkpoint_every=10, progress=lambda done, total: seen.append((done, total)))
    assert curves.strategies == ("entropy", "random", "batch-expected-kl")
    assert_array_equal(curves.demonstrations, [0, 10, 20, 25])
    assert curves.kl.shape == (3, 2, 4)
    # Before any recording every strategy scores the prior against the same targets.
    for values in (curves.kl, curves.plan_regret, curves.plan_agreement,
                   curves.normalized_entropy, curves.best_plan_change):
        assert_allclose(values[:, :, 0], values[:1, :, 0].repeat(3, axis=0))
    assert seen[-1] == (150, 150) and len(seen) == 150
    assert np.all((curves.expected_plan_agreement >= 0) & (curves.expected_plan_agreement <= 1))
    # Plans changed over 100 recordings: no checkpoint that far back yet.
    assert sorted(curves.changed_plans) == [100, 200, 300]
    assert np.isnan(curves.changed_plans[100]).all()
    again = _loop(model, ["entropy", "random", "batch-expected-kl"], 25, 2, checkpoint_every=10)
    assert_array_equal(again.kl, curves.kl)


def test_the_plans_changed_over_a_window_are_counted_against_the_checkpoint_that_far_back() -> None:
    curves = _loop(_model(_SMALL), ["random"], 300, 1, checkpoint_every=100)
    changed = curves.changed_plans[100][0, 0]
    assert np.isnan(changed[0]) and not np.isnan(changed[1:]).any()
    assert np.all((changed[1:] >= 0) & (changed[1:] <= 1))
    assert np.isnan(curves.changed_plans[300][0, 0, :3]).all()
    assert not np.isnan(curves.changed_plans[300][0, 0, 3])


def _converging(name: str) -> LearningCurves:
    model = build_lab_model(transition_p=_SMALL, feasible=np.ones((1, 5), dtype=bool), horizon=2,
                            prior_strength=5.0)
    return _loop(model, [name], 400, 2, checkpoint_every=100,
                 population=PopulationSettings(concentration=3.0))


@pytest.mark.parametrize("name", ["random", "expected-kl", "expected-kl-path"])
def test_learning_converges_towards_the_target(name: str) -> None:
    curves = _converging(name)
    kl = curves.kl[0].mean(axis=0)
    assert kl[-1] < 0.4 * kl[0]
    assert curves.plan_regret[0].mean(axis=0)[-1] <= curves.plan_regret[0].mean(axis=0)[0]


def test_entropy_learns_but_stalls_on_the_sets_humans_find_equally_good() -> None:
    # H' measures the humans' spread, which recordings do not shrink: after the first 100
    # recordings the entropy strategy keeps asking the same parent sets.
    kl = _converging("entropy").kl[0].mean(axis=0)
    assert kl[1] < 0.6 * kl[0]
    assert kl[-1] > 0.9 * kl[1]
