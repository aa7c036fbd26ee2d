"""Plan regret and plan agreement against a slow reference."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose

from app.model.planning.measures import plan_measures, plan_scores, truth_ratios
from app.model.policy import Policy

_N = 4
_Q = arrays(np.float64, (_N, _N, _N), elements=st.sampled_from([0.0, 0.25, 0.25, 0.5, 1.0])
            | st.floats(0.0, 1.0))


def _chain(draw: st.DrawFn) -> tuple[int, list[int]]:
    goal = draw(st.integers(0, _N - 1))
    chain = draw(st.lists(st.integers(0, _N - 1), min_size=1, max_size=4))
    return goal, chain


_PAIRS = st.lists(st.composite(_chain)(), min_size=0, max_size=6)


def _reference_score(q: np.ndarray, goal: int, chain: list[int]) -> float:
    """The issue's definition, one step at a time."""
    if chain[-1] != goal:
        return 0.0
    score = 1.0
    for here, there in zip(chain[:-1], chain[1:], strict=True):
        best = max(q[here, goal, a] for a in range(_N) if a != here)
        ratio = 0.0 if best <= 0 or there == here else q[here, goal, there] / best
        score *= 1.0 if ratio >= 1 - 1e-9 else ratio
    return score


def _padded(pairs: list[tuple[int, list[int]]]) -> tuple[np.ndarray, np.ndarray]:
    chains = np.full((len(pairs), 5), -1)
    for row, (_, chain) in enumerate(pairs):
        chains[row, :len(chain)] = chain
    return chains, np.array([goal for goal, _ in pairs], dtype=np.int64)


@settings(max_examples=80, deadline=None)
@given(_Q, _PAIRS)
def test_plan_scores_match_the_step_by_step_definition(q: np.ndarray, pairs) -> None:
    truth = Policy(q, np.zeros((_N, _N), dtype=np.int8))
    chains, goals = _padded(pairs)
    expected = [_reference_score(q, goal, chain) for goal, chain in pairs]
    assert_allclose(plan_scores(chains, goals, truth_ratios(truth)), expected, atol=1e-12)
    measures = plan_measures(chains, goals, truth_ratios(truth))
    if pairs:
        assert abs(measures.regret - (1 - np.mean(expected))) < 1e-12
        assert measures.agreement == np.mean([s == 1.0 for s in expected])
    else:
        assert (measures.regret, measures.agreement) == (0.0, 1.0)


def test_tied_moves_both_score_one_and_a_worse_move_its_ratio() -> None:
    q = np.zeros((3, 3, 3))
    q[0, 2] = [0.0, 0.5, 0.5]  # from 0 to goal 2: straight or via 1, tied
    q[1, 2] = [0.2, 0.0, 0.8]
    ratios = truth_ratios(Policy(q, np.zeros((3, 3), dtype=np.int8)))
    chains = np.array([[0, 2, -1], [0, 1, 2], [1, 0, 2], [0, 1, -1]])
    goals = np.array([2, 2, 2, 2])
    assert_allclose(plan_scores(chains, goals, ratios), [1.0, 1.0, 0.25, 0.0])
    measures = plan_measures(chains, goals, ratios)
    assert measures.agreement == 0.5 and abs(measures.regret - (1 - 2.25 / 4)) < 1e-12
