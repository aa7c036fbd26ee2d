"""The grasp attributes, the in-hand movements and each transition rule (III-A.1)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.taxonomy import (
    CATEGORIES,
    OPPOSITIONS,
    PAPER_CLASS_PROBABILITIES,
    RULES,
    THUMB_POSITIONS,
    Grasp,
    GraspObject,
    Movement,
    TransitionClass,
    class_probability_matrix,
    classify_transition,
    contact_break,
    derive_transition_classes,
    feasibility_matrix,
    grasp_id,
    grasp_index,
    movements_between,
    opposition_jump,
    power_pad_regrasp,
    several_movements,
    single_movement,
    too_many_movements,
    unstable_thumb,
    vf2_digits,
)

EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE
SLIDE, ROLL, GAIT = Movement.PALMAR_SLIDE, Movement.RADIAL_ROLL, Movement.FINGER_GAITING


def grasp(
    grasp_id: int, category: str, opposition: str, thumb: str, virtual_fingers: str
) -> Grasp:
    """A hand-made grasp named after its id."""
    return Grasp(grasp_id, f"g{grasp_id}", category, opposition, thumb, virtual_fingers)


def decide(source: Grasp, target: Grasp) -> tuple[TransitionClass, str]:
    """The class of source -> target and the rule that decided it."""
    rule = classify_transition(source, target)
    return rule.transition_class, rule.rule


# Hand-made grasps, named by what they are like in the taxonomy.
WRAP = grasp(1, "power", "palm", "abducted", "2-5")  # like Medium Wrap
WRAP_ADDUCTED = grasp(2, "power", "palm", "adducted", "2-5 (1)")  # like Adducted Thumb
PRISMATIC = grasp(3, "precision", "pad", "abducted", "2-5")  # like Prismatic 4 Finger
TRIPOD = grasp(4, "precision", "pad", "abducted", "2-3")
PINCH = grasp(5, "precision", "pad", "abducted", "2")  # like Tip Pinch
PARALLEL = grasp(6, "precision", "pad", "adducted", "2-5")  # like Parallel Extension
LATERAL = grasp(7, "intermediate", "side", "adducted", "2")
WRITING = grasp(8, "precision", "side", "abducted", "3")  # like Writing Tripod
POWER_PAD = grasp(9, "power", "pad", "abducted", "2-5")  # like Extension Type
RING_MIDDLE = grasp(10, "precision", "pad", "abducted", "3-4")  # no finger shared with PINCH
EXTENSION = grasp(11, "power", "palm", "adducted", "3-5 (2)")  # like Index Finger Extension


def test_grasp_ids_and_array_indices_are_one_apart() -> None:
    assert grasp_index(1) == 0 and grasp_index(33) == 32
    assert grasp_id(0) == 1 and grasp_id(grasp_index(17)) == 17
    with pytest.raises(ValueError):
        grasp_index(0)
    with pytest.raises(ValueError):
        grasp_id(-1)


@pytest.mark.parametrize(
    ("field", "digits"),
    [("2", {2}), ("2-5", {2, 3, 4, 5}), ("3-5 (2)", {3, 4, 5}), ("2-5 ((1))", {2, 3, 4, 5})],
)
def test_vf2_digits_reads_the_feix_notation(field: str, digits: set[int]) -> None:
    assert vf2_digits(field) == digits


@pytest.mark.parametrize("field", ["", "1", "1-3", "5-2", "2-6", "2,3", "2-5 (", "two"])
def test_vf2_digits_rejects_other_text(field: str) -> None:
    with pytest.raises(ValueError):
        vf2_digits(field)


@pytest.mark.parametrize(
    ("category", "opposition", "thumb"),
    [("strong", "pad", "abducted"), ("power", "tip", "abducted"), ("power", "pad", "up")],
)
def test_grasp_rejects_values_outside_the_taxonomy(
    category: str, opposition: str, thumb: str
) -> None:
    with pytest.raises(ValueError):
        grasp(1, category, opposition, thumb, "2-5")


def test_grasp_object_rejects_shapes_and_sizes_outside_ref_13() -> None:
    with pytest.raises(ValueError, match="shape"):
        GraspObject("x", "X", "square", "small", frozenset(), "")
    with pytest.raises(ValueError, match="size"):
        GraspObject("x", "X", "flat", "huge", frozenset(), "")


def test_side_opposition_counts_the_index_as_touching() -> None:
    assert WRITING.fingers == {2, 3}
    assert LATERAL.fingers == {2}
    assert EXTENSION.fingers == {3, 4, 5}


@pytest.mark.parametrize(
    ("source", "target", "movements"),
    [
        (WRAP, PRISMATIC, (SLIDE,)),
        (TRIPOD, WRITING, (ROLL,)),
        (WRAP, LATERAL, (SLIDE, ROLL, GAIT, GAIT)),
        (WRAP, WRAP_ADDUCTED, (GAIT,)),
        (PINCH, TRIPOD, (GAIT,)),
        (TRIPOD, PINCH, (GAIT,)),
        (TRIPOD, RING_MIDDLE, (GAIT, GAIT)),
        (PRISMATIC, POWER_PAD, (Movement.SQUEEZE,)),
        (WRAP, POWER_PAD, (SLIDE, Movement.SQUEEZE)),
        (WRAP, grasp(12, "power", "palm", "abducted", "2-5"), (Movement.SQUEEZE,)),
        (PINCH, grasp(12, "precision", "pad", "abducted", "2"), (Movement.PINCH,)),
        (LATERAL, grasp(12, "intermediate", "side", "adducted", "2"),
         (Movement.INTERDIGITAL_STEP,)),
    ],
)
def test_movements_one_per_changed_attribute(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> None:
    assert movements_between(source, target) == movements


def test_contact_break_needs_disjoint_fingers() -> None:
    movements = movements_between(PINCH, RING_MIDDLE)
    assert contact_break(PINCH, RING_MIDDLE, movements) is IMPOSSIBLE
    assert contact_break(PINCH, TRIPOD, movements_between(PINCH, TRIPOD)) is None
    assert decide(PINCH, RING_MIDDLE) == (IMPOSSIBLE, "contact_break")


def test_opposition_jump_only_between_palm_and_side() -> None:
    assert decide(WRAP, WRITING) == (IMPOSSIBLE, "opposition_jump")
    assert decide(LATERAL, WRAP_ADDUCTED) == (IMPOSSIBLE, "opposition_jump")
    assert opposition_jump(WRAP, PRISMATIC, (SLIDE,)) is None
    assert opposition_jump(TRIPOD, WRITING, (ROLL,)) is None


def test_power_pad_regrasp_only_when_the_opposition_changes() -> None:
    assert decide(WRAP, POWER_PAD) == (IMPOSSIBLE, "power_pad_regrasp")
    assert decide(POWER_PAD, WRAP) == (IMPOSSIBLE, "power_pad_regrasp")
    power_pad_pinch = grasp(12, "power", "pad", "abducted", "2")  # like Ring
    assert decide(power_pad_pinch, LATERAL) == (IMPOSSIBLE, "power_pad_regrasp")
    assert power_pad_regrasp(PRISMATIC, POWER_PAD, (Movement.SQUEEZE,)) is None
    assert decide(PRISMATIC, POWER_PAD) == (EASY, "single_movement")


def test_too_many_movements_from_three_on() -> None:
    # Slide to the palm, thumb adducts, three fingers added.
    assert decide(PINCH, WRAP_ADDUCTED) == (IMPOSSIBLE, "too_many_movements")
    assert too_many_movements(WRAP, TRIPOD, (SLIDE, GAIT)) is None


def test_unstable_thumb_needs_the_thumb_to_oppose() -> None:
    assert decide(PRISMATIC, PARALLEL) == (COMPLEX, "unstable_thumb")
    assert decide(PINCH, LATERAL) == (COMPLEX, "unstable_thumb")
    # With the palm holding the object the thumb moves freely: one easy gaiting.
    assert unstable_thumb(WRAP, WRAP_ADDUCTED, (GAIT,)) is None
    assert decide(WRAP, WRAP_ADDUCTED) == (EASY, "single_movement")


def test_single_and_several_movements() -> None:
    assert single_movement(WRAP, PRISMATIC, (SLIDE,)) is EASY
    assert single_movement(WRAP, TRIPOD, (SLIDE, GAIT)) is None
    assert several_movements(WRAP, TRIPOD, (SLIDE, GAIT)) is COMPLEX
    assert decide(WRAP, TRIPOD) == (COMPLEX, "several_movements")
    assert decide(TRIPOD, WRITING) == (EASY, "single_movement")


def test_the_last_rule_decides_everything() -> None:
    assert RULES[-1] is several_movements
    assert classify_transition(PINCH, PARALLEL).rule in {rule.__name__ for rule in RULES}


def test_a_grasp_to_itself_is_not_a_transition() -> None:
    with pytest.raises(ValueError, match="hold"):
        classify_transition(WRAP, WRAP)


def test_derive_classifies_every_ordered_pair_of_distinct_grasps() -> None:
    grasps = [WRAP, PRISMATIC, TRIPOD, WRITING]
    derived = derive_transition_classes(grasps)
    assert set(derived) == {(a.id, b.id) for a in grasps for b in grasps if a.id != b.id}
    assert derived[1, 3].transition_class is EASY
    assert derived[1, 8].transition_class is IMPOSSIBLE


def test_class_probability_matrix_uses_the_class_of_each_pair() -> None:
    classes = {(1, 2): EASY, (2, 1): COMPLEX, (1, 3): IMPOSSIBLE, (3, 1): EASY,
               (2, 3): COMPLEX, (3, 2): IMPOSSIBLE}
    p = class_probability_matrix(classes, PAPER_CLASS_PROBABILITIES, 3)
    assert_allclose(p, [[0.0, 0.8, 0.0], [0.2, 0.0, 0.2], [0.8, 0.0, 0.0]])


def test_class_probability_matrix_rejects_missing_pairs_and_bad_probabilities() -> None:
    with pytest.raises(ValueError, match="2 -> 1"):
        class_probability_matrix({(1, 2): EASY}, PAPER_CLASS_PROBABILITIES, 2)
    with pytest.raises(ValueError, match="easy"):
        class_probability_matrix({(1, 2): EASY, (2, 1): EASY},
                                 {EASY: 1.5, COMPLEX: 0.2, IMPOSSIBLE: 0.0}, 2)


def test_feasibility_matrix_marks_the_impossible_grasps() -> None:
    objects = [
        GraspObject("ball", "Ball", "rounded", "small", frozenset({2}), "no thin part"),
        GraspObject("key", "Key", "flat", "small", frozenset({1, 3}), "too small to wrap"),
    ]
    assert_array_equal(feasibility_matrix(objects, 3), [[True, False, True], [False, True, False]])
    assert feasibility_matrix([], 3).shape == (0, 3)
    with pytest.raises(ValueError, match="grasp 4"):
        feasibility_matrix([GraspObject("a", "A", "flat", "long", frozenset({4}), "")], 3)


@st.composite
def grasps(draw: st.DrawFn, grasp_id: int) -> Grasp:
    """A random grasp with any attributes of the taxonomy's vocabulary."""
    first = draw(st.integers(2, 5))
    last = draw(st.integers(first, 5))
    fingers = str(first) if first == last else f"{first}-{last}"
    return grasp(grasp_id, draw(st.sampled_from(CATEGORIES)), draw(st.sampled_from(OPPOSITIONS)),
                 draw(st.sampled_from(THUMB_POSITIONS)), fingers)


@given(grasps(1), grasps(2))
def test_rules_are_symmetric_and_agree_with_the_movement_count(
    source: Grasp, target: Grasp
) -> None:
    forward, backward = classify_transition(source, target), classify_transition(target, source)
    assert forward.transition_class is backward.transition_class
    assert sorted(m.value for m in forward.movements) == sorted(m.value for m in backward.movements)
    if forward.transition_class is EASY:
        assert len(forward.movements) == 1
    if len(forward.movements) >= 3:
        assert forward.transition_class is IMPOSSIBLE
