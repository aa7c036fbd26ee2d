"""The paper's ball experiment (IV, Figs. 8-9) with simulated subjects."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.model.active.entropy import entropies, rank_parent_sets
from app.model.experiments.paper import PAPER_POPULATION, paper_ball_experiment
from app.model.experiments.simulation import PopulationSettings
from app.model.lab import build_lab_model
from app.model.learning import count_tensor, observations
from app.model.planning.kbest import best_sequences
from app.model.taxonomy import PAPER_CLASS_PROBABILITIES, feasibility_matrix
from app.seed import load_seed


def _model(p, counts=None):
    return build_lab_model(transition_p=p, feasible=np.ones((1, p.shape[0]), dtype=bool),
                           horizon=3, prior_strength=30.0, counts=counts)


def _counts(result):
    observed = ((0, o) for r in result.recordings for o in observations(r.grasps, 3))
    return count_tensor(observed, 1, 6)


_P = np.random.default_rng(0).choice([0.0, 0.2, 0.8, 0.8], (6, 6))


def test_experiment_records_every_subject_on_every_queried_parent_set() -> None:
    model = _model(_P)
    result = paper_ball_experiment(model, 0, np.random.default_rng(1), queries=5, subjects=3)
    ranked = rank_parent_sets(model.prior, 0)
    assert result.queried == tuple(zip(ranked.state[:5].tolist(), ranked.goal[:5].tolist(),
                                       strict=True))
    assert len(result.recordings) == 15
    for n, recording in enumerate(result.recordings):
        assert recording.subject == n // 5
        start, goal = result.queried[n % 5]
        assert (recording.grasps[0], recording.grasps[-1]) == (start, goal)
    transitions = sum(len(r.grasps) - 1 for r in result.recordings)
    assert sum(c.observations for c in result.changes) == transitions
    assert result.prior_strength == 30.0


def test_entropy_changes_follow_eq_17_and_the_reasons_are_consistent() -> None:
    model = _model(_P)
    result = paper_ball_experiment(model, 0, np.random.default_rng(2), queries=5, subjects=3)
    counts = _counts(result)
    after = entropies(_model(_P, counts).learned.q[0])
    before = entropies(model.prior.q[0])
    assert len(result.changes) == int(model.prior.decided[0].sum())
    assert len(result.modified) > len(result.queried)  # paper IV: more than the queried sets move
    for change in result.changes:
        s, g = change.state, change.goal
        assert_allclose([change.normalized_before, change.normalized_after],
                        [before.normalized[s, g], after.normalized[s, g]])
        assert change.delta == change.normalized_before - change.normalized_after
        assert change.observations == counts[0, s, g].sum()
        assert bool(change.reason) == (change.normalized_after > change.normalized_before + 1e-12)
        if change.observations == 0:
            assert abs(change.delta) < 1e-12
        if change.reason == "single-action":
            assert change.actions_before == 1
        elif change.reason == "new-action":
            assert change.actions_after > change.actions_before > 1
        elif change.reason == "flatter":
            assert change.actions_after == change.actions_before
    assert len(result.gained) == sum(result.gained_reasons().values())


def test_plan_changes_are_exactly_the_best_plans_that_differ() -> None:
    model = _model(_P)
    result = paper_ball_experiment(model, 0, np.random.default_rng(3), queries=8, subjects=5,
                                   population=PopulationSettings(concentration=2.0))
    counts = _counts(result)
    learned = _model(_P, counts).learned
    expected = []
    for start, goal in np.argwhere(model.prior.decided[0]).tolist():
        before = best_sequences(model.prior.q[0, :, goal, :], model.success[0], start, goal, 3)
        after = best_sequences(learned.q[0, :, goal, :], model.success[0], start, goal, 3)
        if before[0].grasps != after[0].grasps:
            expected.append((goal, start, before[0].grasps, after[0].grasps))
    found = [(c.goal, c.start, c.before.grasps, c.after.grasps) for c in result.plan_changes]
    assert sorted(found) == sorted(expected)
    assert expected  # concentration 2 moves the humans far enough from the expert to show


def test_a_single_action_set_gains_entropy_when_humans_show_an_impossible_move() -> None:
    # Towards goal 3, grasp 0 can only move to 1 (the expert's 0 -> 2 is impossible); the
    # subjects sometimes do 0 -> 2 -> 3 anyway, as in the paper's three sets (IV).
    p = np.array([[0, 0.8, 0, 0], [0, 0, 0, 0.8], [0, 0, 0, 0.8], [0, 0, 0, 0]])
    model = _model(p)
    assert entropies(model.prior.q[0]).actions[0, 3] == 1
    result = paper_ball_experiment(model, 0, np.random.default_rng(4), subjects=5,
                                   population=PopulationSettings(novel_fraction=1.0,
                                                                 novel_mass=0.5))
    gained = {(c.state, c.goal): c.reason for c in result.gained}
    assert gained[0, 3] == "single-action"


def test_the_experiment_starts_from_the_initial_policy() -> None:
    counts = np.zeros((1, 6, 6, 6), dtype=np.int64)
    counts[0, 0, 3, 1] = 1
    with pytest.raises(ValueError, match="initial policy"):
        paper_ball_experiment(_model(_P, counts), 0, np.random.default_rng(0))


def test_paper_ball_on_the_seed_data() -> None:
    seed = load_seed()
    n_grasps = len(seed.grasps)
    model = build_lab_model(
        transition_p=seed.object_classes.probabilities(PAPER_CLASS_PROBABILITIES),
        feasible=feasibility_matrix(seed.objects, n_grasps), horizon=5, prior_strength=30.0)
    ball = [o.id for o in seed.objects].index("ball")
    result = paper_ball_experiment(model, ball, np.random.default_rng(0),
                                   population=PAPER_POPULATION)
    assert len(result.queried) == 20 and len(result.recordings) == 100
    assert len(result.modified) > 20
    queried = [c for c in result.modified if c.queried]
    assert len(queried) == 20
    # Paper IV: entropy slightly decreases for most sets, the policy being confirmed.
    assert np.mean([c.delta > 0 for c in result.modified]) > 0.5
