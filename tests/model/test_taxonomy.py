"""The grasp attributes, the hand changes and their movements, each transition rule, the grasps
the hand passes through, and every object's classes (III-A.1)."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.taxonomy import (
    CATEGORIES,
    CLASS_CODES,
    CLASS_OF_CODE,
    FINGER_POSTURES,
    GRASP_SHAPES,
    OPPOSITIONS,
    PAPER_CLASS_PROBABILITIES,
    THUMB_POSITIONS,
    Grasp,
    GraspObject,
    Movement,
    ObjectPart,
    TransitionClass,
    aperture_range,
    feasibility_matrix,
    grasp_id,
    grasp_index,
    part_adjacency,
    part_holds,
    vf2_digits,
)
from app.model.transition_rules import (
    INFEASIBLE_GRASP,
    INTERMEDIATE_GRASP,
    OBJECT_OVERRIDE,
    OVERRIDE,
    PART_SLIDE,
    PARTS_APART,
    RULES,
    SLIDE_AND_REGRASP,
    TransitionRule,
    classify_transition,
    contact_break,
    derive_transition_classes,
    every_order_passes,
    flat_on_palm,
    hand_changes,
    movements_between,
    object_classes,
    palm_to_finger_translation,
    several_movements,
    single_movement,
    thumb_lets_go,
    unstable_thumb,
    waypoints,
)

EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE
SLIDE, ROLL, GAIT = Movement.PALMAR_SLIDE, Movement.RADIAL_ROLL, Movement.FINGER_GAITING
SQUEEZE = Movement.SQUEEZE

#: The finger posture each opposition takes unless a grasp says otherwise.
_POSTURE = {"palm": "curled", "pad": "pads", "side": "side"}


def grasp(
    grasp_id: int, category: str, opposition: str, thumb: str, virtual_fingers: str,
    shape: str = "cylinder", aperture: str = "8-35", palm_contact: bool | None = None,
    posture: str | None = None, thumb_contact: bool = True,
) -> Grasp:
    """A hand-made grasp named after its id; the palm touches in palm opposition by default,
    the fingers curl in the palm, hold on their pads in pad opposition, by their side in side
    opposition."""
    palm = opposition == "palm" if palm_contact is None else palm_contact
    return Grasp(grasp_id, f"g{grasp_id}", category, opposition, thumb, virtual_fingers, shape,
                 aperture, palm, posture or _POSTURE[opposition], thumb_contact)


def decide(source: Grasp, target: Grasp) -> tuple[TransitionClass, str]:
    """The class of source -> target and the rule that decided it."""
    rule = classify_transition(source, target)
    return rule.transition_class, rule.rule


# Hand-made grasps, named by what they are like in the taxonomy.
WRAP = grasp(1, "power", "palm", "abducted", "2-5")  # like Small Diameter
WRAP_ADDUCTED = grasp(2, "power", "palm", "adducted", "2-5 (1)")  # like Light Tool
PRISMATIC = grasp(3, "precision", "pad", "abducted", "2-5")  # like Prismatic 4 Finger
TRIPOD = grasp(4, "precision", "pad", "abducted", "2-3")
PINCH = grasp(5, "precision", "pad", "abducted", "2")  # like Tip Pinch
PARALLEL = grasp(6, "precision", "pad", "adducted", "2-5", "flat", posture="extended")
LATERAL = grasp(7, "intermediate", "side", "adducted", "2", "flat")
WRITING = grasp(8, "precision", "side", "abducted", "3")  # like Writing Tripod
SPHERE_FINGERS = grasp(9, "power", "pad", "abducted", "2-5", "sphere", posture="curled")
RING_MIDDLE = grasp(10, "precision", "pad", "abducted", "3-4")  # no finger shared with PINCH
EXTENSION = grasp(11, "power", "palm", "adducted", "3-5 (2)")  # like Index Finger Extension
HOOK = grasp(12, "power", "palm", "adducted", "2-5", palm_contact=False, thumb_contact=False)
ADDUCTION = grasp(13, "intermediate", "side", "abducted", "3", thumb_contact=False)
LATERAL_TRIPOD = grasp(14, "intermediate", "side", "adducted", "3")
PALMAR = grasp(15, "power", "palm", "adducted", "2-5", "flat", posture="extended")
POWER_SPHERE = grasp(16, "power", "palm", "abducted", "2-5", "sphere")
PRECISION_SPHERE = grasp(17, "precision", "pad", "abducted", "2-5", "sphere")
TIP = grasp(19, "precision", "pad", "abducted", "2", posture="tips")  # like Tip Pinch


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


@pytest.mark.parametrize(("text", "extents"), [("8-35", (8.0, 35.0)), ("0.5-12", (0.5, 12.0))])
def test_an_aperture_is_a_range_of_mm(text: str, extents: tuple[float, float]) -> None:
    assert aperture_range(text) == extents


@pytest.mark.parametrize("text", ["small", "35-8", "0-12", "8 - 35", "8-", "-8-35"])
def test_an_aperture_that_is_no_rising_range_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match="aperture"):
        aperture_range(text)


@pytest.mark.parametrize(
    ("category", "opposition", "thumb", "shape", "aperture", "message"),
    [("strong", "pad", "abducted", "disk", "8-35", "category"),
     ("power", "tip", "abducted", "disk", "8-35", "opposition"),
     ("power", "pad", "up", "disk", "8-35", "thumb"),
     ("power", "pad", "abducted", "cube", "8-35", "object_shape"),
     ("power", "pad", "abducted", "disk", "huge", "aperture")],
)
def test_grasp_rejects_values_outside_the_vocabulary(
    category: str, opposition: str, thumb: str, shape: str, aperture: str, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        grasp(1, category, opposition, thumb, "2-5", shape, aperture, posture="pads")


def test_only_a_palm_grasp_can_touch_the_palm() -> None:
    with pytest.raises(ValueError, match="palm_contact"):
        grasp(1, "precision", "pad", "abducted", "2-5", palm_contact=True)


def test_the_finger_posture_follows_the_opposition() -> None:
    with pytest.raises(ValueError, match="finger_posture"):
        grasp(1, "precision", "pad", "abducted", "2", posture="bent")
    with pytest.raises(ValueError, match="side exactly in side opposition"):
        grasp(1, "precision", "pad", "abducted", "2", posture="side")
    with pytest.raises(ValueError, match="side exactly in side opposition"):
        grasp(1, "intermediate", "side", "adducted", "2", posture="pads")
    with pytest.raises(ValueError, match="curled or extended"):
        grasp(1, "power", "palm", "abducted", "2-5", posture="pads")


def test_grasp_object_rejects_shapes_sizes_and_badly_joined_parts() -> None:
    with pytest.raises(ValueError, match="shape"):
        GraspObject("x", "X", "square", "small", frozenset(), "")
    with pytest.raises(ValueError, match="size"):
        GraspObject("x", "X", "flat", "huge", frozenset(), "")
    with pytest.raises(ValueError, match=r"part 'cap' is held by grasps \[2\]"):
        GraspObject("x", "X", "flat", "small", frozenset({2}), "",
                    (ObjectPart("cap", frozenset({1, 2})),))
    with pytest.raises(ValueError, match=r"grasps \[2\] hold both 'neck' and 'cap'"):
        GraspObject("x", "X", "flat", "small", frozenset(), "",
                    (ObjectPart("neck", frozenset({1, 2})), ObjectPart("cap", frozenset({2}))))
    with pytest.raises(ValueError, match=r"adjacent to \['lid'\]"):
        GraspObject("x", "X", "flat", "small", frozenset(), "",
                    (ObjectPart("neck", frozenset({1}), frozenset({"lid"})),))


def test_an_objects_part_of_a_grasp() -> None:
    assert BOTTLE.part_of(2).name == "neck" and BOTTLE.part_of(3).name == "cap"
    assert BOTTLE.part_of(9) is None


def test_side_opposition_counts_the_index_as_touching() -> None:
    assert WRITING.fingers == {2, 3}
    assert LATERAL.fingers == {2}
    assert EXTENSION.fingers == {3, 4, 5}


@pytest.mark.parametrize(
    ("source", "target", "movements"),
    [
        # Fist to fingertips: the slide carries the object between the curled fingers and the
        # pads, no squeeze on top.
        (WRAP, PRISMATIC, (SLIDE,)),
        (TRIPOD, WRITING, (ROLL,)),
        # The thumb goes with the slide and the roll it drives: no movement of its own; the
        # curled fingers close against the object's side besides.
        (WRAP, LATERAL, (SLIDE, ROLL, GAIT, SQUEEZE)),
        (WRAP, WRAP_ADDUCTED, (GAIT,)),
        (PINCH, TRIPOD, (GAIT,)),
        (TRIPOD, PINCH, (GAIT,)),
        (TRIPOD, RING_MIDDLE, (GAIT, GAIT)),
        (PRISMATIC, SPHERE_FINGERS, (SQUEEZE,)),
        (WRAP, SPHERE_FINGERS, (SLIDE,)),
        # Curled fingers to extended ones, with or without the palm: a squeeze besides.
        (WRAP_ADDUCTED, PARALLEL, (SLIDE, SQUEEZE)),
        (HOOK, PARALLEL, (GAIT, SQUEEZE)),
        # The hook's thumb is off the object: placing it is a gaiting.
        (HOOK, LATERAL, (ROLL, GAIT, GAIT, SQUEEZE)),
        (HOOK, WRAP_ADDUCTED, (SLIDE, GAIT)),  # the hook's thumb is placed: it was off
        (PINCH, LATERAL, (ROLL,)),  # the key-grip roll: the thumb stays on the object
        (TIP, PINCH, (Movement.PINCH,)),  # the contact moves from the tips to the pads
        (LATERAL, TIP, (ROLL, Movement.PINCH)),
        (ADDUCTION, LATERAL_TRIPOD, (GAIT,)),
        (WRAP, grasp(18, "power", "palm", "abducted", "2-5"), (SQUEEZE,)),
        (PINCH, grasp(18, "precision", "pad", "abducted", "2"), (Movement.PINCH,)),
        (LATERAL, grasp(18, "intermediate", "side", "adducted", "2"),
         (Movement.INTERDIGITAL_STEP,)),
    ],
)
def test_movements_one_per_changed_attribute(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> None:
    assert movements_between(source, target) == movements


def test_fingers_placed_or_lifted_together_are_one_change() -> None:
    assert [c.attribute for c in hand_changes(PRECISION_SPHERE, PINCH)] == ["lift"]
    assert hand_changes(PRECISION_SPHERE, PINCH)[0].before == {3, 4, 5}
    assert [c.attribute for c in hand_changes(TRIPOD, RING_MIDDLE)] == ["place", "lift"]


def test_contact_break_needs_nothing_to_hold_in_both() -> None:
    hook_without_index = grasp(18, "power", "palm", "adducted", "3-5", palm_contact=False,
                               thumb_contact=False)
    assert decide(PINCH, hook_without_index) == (IMPOSSIBLE, "contact_break")
    assert contact_break(PINCH, TRIPOD, movements_between(PINCH, TRIPOD)) is None
    # The thumb keeps the object while every finger changes: not a break.
    assert contact_break(PINCH, RING_MIDDLE, movements_between(PINCH, RING_MIDDLE)) is None
    assert decide(PINCH, RING_MIDDLE) == (COMPLEX, "several_movements")


def test_unstable_thumb_needs_the_thumb_to_oppose() -> None:
    fingertip_adducted = grasp(18, "precision", "pad", "adducted", "2-5")
    assert decide(PRISMATIC, fingertip_adducted) == (COMPLEX, "unstable_thumb")
    # Rolled onto the index's side, the thumb goes with the roll: one easy movement.
    assert unstable_thumb(PINCH, LATERAL, (ROLL,)) is None
    assert decide(PINCH, LATERAL) == (EASY, "single_movement")
    # With the palm holding the object the thumb moves freely: one easy gaiting.
    assert unstable_thumb(WRAP, WRAP_ADDUCTED, (GAIT,)) is None
    assert decide(WRAP, WRAP_ADDUCTED) == (EASY, "single_movement")
    # Placing a thumb that did not touch the object only adds a hold (23 -> 25).
    assert unstable_thumb(ADDUCTION, LATERAL_TRIPOD, (GAIT,)) is None
    assert decide(ADDUCTION, LATERAL_TRIPOD) == (EASY, "single_movement")


def test_the_thumb_letting_go_is_complex_and_its_placing_easy() -> None:
    assert thumb_lets_go(LATERAL_TRIPOD, ADDUCTION, (GAIT,)) is COMPLEX
    assert decide(LATERAL_TRIPOD, ADDUCTION) == (COMPLEX, "thumb_lets_go")
    assert thumb_lets_go(ADDUCTION, LATERAL_TRIPOD, (GAIT,)) is None
    # The palm holds the object when the thumb leaves it for a hook: not on that account.
    assert thumb_lets_go(WRAP_ADDUCTED, grasp(18, "power", "palm", "adducted", "2-5",
                                               thumb_contact=False), (GAIT,)) is None


def test_a_flat_object_on_the_flat_palm_is_complex_both_ways() -> None:
    flat_fingers = grasp(18, "power", "pad", "adducted", "2-5", "flat", posture="extended")
    assert flat_on_palm(PALMAR, flat_fingers, (SLIDE,)) is COMPLEX
    assert flat_on_palm(flat_fingers, PALMAR, (SLIDE,)) is COMPLEX
    assert decide(PALMAR, flat_fingers) == (COMPLEX, "flat_on_palm")
    assert flat_on_palm(POWER_SPHERE, PRECISION_SPHERE, (SLIDE,)) is None


def test_a_cylinder_leaves_the_palm_for_the_pads_as_a_complex_translation() -> None:
    assert decide(WRAP, PRISMATIC) == (COMPLEX, "palm_to_finger_translation")
    assert decide(PRISMATIC, WRAP) == (EASY, "single_movement")
    # A ball stays enclosed by the fingers round it: one easy slide.
    assert palm_to_finger_translation(POWER_SPHERE, PRECISION_SPHERE, (SLIDE,)) is None
    assert decide(POWER_SPHERE, PRECISION_SPHERE) == (EASY, "single_movement")


def test_single_and_several_movements() -> None:
    assert single_movement(PRISMATIC, WRAP, (SLIDE,)) is EASY
    assert single_movement(WRAP, TRIPOD, (SLIDE, GAIT)) is None
    assert several_movements(WRAP, TRIPOD, (SLIDE, GAIT)) is COMPLEX
    assert decide(TRIPOD, WRITING) == (EASY, "single_movement")
    # Three movements or more are complex too (III-A.1: "two actions or more").
    assert decide(WRAP, LATERAL) == (COMPLEX, "several_movements")


def test_the_last_rule_decides_everything() -> None:
    assert RULES[-1] is several_movements
    assert classify_transition(PINCH, PARALLEL).rule in {rule.__name__ for rule in RULES}


def test_a_grasp_to_itself_is_not_a_transition() -> None:
    with pytest.raises(ValueError, match="hold"):
        classify_transition(WRAP, WRAP)


def test_a_transition_of_one_movement_passes_through_no_grasp() -> None:
    # 9 Palmar Pinch -> 14 Tripod places the middle finger: nothing is on the way.
    assert waypoints(PINCH, TRIPOD, [PINCH, TRIPOD, PRECISION_SPHERE, RING_MIDDLE]) == {}


def test_fingers_lifted_together_do_not_stop_at_a_grasp_with_some_of_them() -> None:
    # 13 Precision Sphere -> 24 Tip Pinch lifts three fingers at once: not via the tripod.
    assert waypoints(PRECISION_SPHERE, PINCH, [PRECISION_SPHERE, TRIPOD, PINCH]) == {}


def test_a_waypoint_takes_some_of_the_changes_and_the_rest_lead_on() -> None:
    # Fist to two fingertips: the slide reaches the four fingertips, the lift goes on.
    found = waypoints(WRAP, TRIPOD, [WRAP, PRISMATIC, TRIPOD, PINCH])
    assert list(found) == [PRISMATIC.id]
    assert [c.attribute for c in found[PRISMATIC.id]] == ["palm"]
    # A grasp that needs an adjustment besides (another aperture, a squeeze) is not on it.
    other_size = grasp(18, "precision", "pad", "abducted", "2-5", aperture="40-60")
    assert waypoints(WRAP, TRIPOD, [WRAP, other_size, TRIPOD]) == {other_size.id: frozenset(
        hand_changes(WRAP, other_size))}
    assert waypoints(WRAP, other_size, [WRAP, PRISMATIC, other_size]) == {}


def test_every_order_must_stop_at_a_listed_grasp() -> None:
    a, b = ("first", None, None, GAIT), ("second", None, None, GAIT)
    whole = frozenset({a, b})
    assert every_order_passes(whole, {frozenset({a}), frozenset({b})})
    assert not every_order_passes(whole, {frozenset({a})})  # b first avoids it
    assert not every_order_passes(whole, set())


def _slow_every_order_passes(whole: frozenset, stops: set[frozenset]) -> bool:
    """`every_order_passes` spelled out: each permutation of the changes, each proper prefix."""
    return all(any(frozenset(order[:k]) in stops for k in range(1, len(order)))
               for order in itertools.permutations(whole))


@settings(deadline=None)
@given(st.integers(2, 5).flatmap(lambda n: st.tuples(
    st.just(n), st.sets(st.frozensets(st.integers(0, n - 1), min_size=1, max_size=n - 1)))))
def test_every_order_passes_agrees_with_the_permutations(drawn: tuple[int, set]) -> None:
    n, stops = drawn
    whole = frozenset(range(n))
    assert every_order_passes(whole, stops) == _slow_every_order_passes(whole, stops)


# From a tripod to four fingers curled round the object without the thumb: the ring and little
# fingers are placed, the fingers curl, the thumb lets go (three movements). Each one alone
# reaches a listed grasp: PRISMATIC, CURLED_PAIR or THUMBLESS_PAIR.
CURLED_FOUR = grasp(18, "power", "pad", "abducted", "2-5", posture="curled", thumb_contact=False)
CURLED_PAIR = grasp(19, "power", "pad", "abducted", "2-3", posture="curled")
THUMBLESS_PAIR = grasp(20, "precision", "pad", "abducted", "2-3", thumb_contact=False)
STAGED = [TRIPOD, PRISMATIC, CURLED_PAIR, THUMBLESS_PAIR, CURLED_FOUR]


def _rod(grasps: list[Grasp], object_id: str = "rod") -> GraspObject:
    """A one-part object holding exactly these grasps."""
    return GraspObject(object_id, object_id.title(), "rounded", "long", frozenset(), "",
                       (ObjectPart(object_id, frozenset(g.id for g in grasps)),))


def test_derive_makes_impossible_only_what_every_order_passes_through() -> None:
    derived = derive_transition_classes(STAGED, [_rod(STAGED)])
    assert derived[4, 18] == TransitionRule(
        IMPOSSIBLE, (GAIT, GAIT, SQUEEZE), INTERMEDIATE_GRASP, (3, 19, 20),
        ("the thumb lets go", "the ring and little fingers are placed",
         "the fingers curl round it"))
    # Without THUMBLESS_PAIR, letting the thumb go first avoids every listed grasp: direct.
    fewer = [g for g in STAGED if g is not THUMBLESS_PAIR]
    alone = derive_transition_classes(fewer, [_rod(fewer)])
    assert alone[4, 18].transition_class is COMPLEX and alone[4, 18].intermediates == ()
    assert set(derived) == {(a.id, b.id) for a in STAGED for b in STAGED if a.id != b.id}


def test_two_movements_combine_in_one_motion_whatever_grasp_is_on_the_way() -> None:
    # The tripod to the curled pair without the thumb: letting go first stops at
    # THUMBLESS_PAIR, curling first at CURLED_PAIR; but the hand combines two movements in one
    # motion (the paper's complex combination).
    curled_thumbless = grasp(21, "power", "pad", "abducted", "2-3", posture="curled",
                             thumb_contact=False)
    grasps = [*STAGED, curled_thumbless]
    assert set(waypoints(TRIPOD, curled_thumbless, grasps)) == {19, 20}
    assert derive_transition_classes(grasps, [_rod(grasps)])[4, 21].transition_class is COMPLEX


def test_a_grasp_some_object_lacks_is_no_stop_on_the_way() -> None:
    # On the stick the hand cannot stop at THUMBLESS_PAIR, so the direct move exists there:
    # the easiest class over the objects wins (III-A.1).
    stick = _rod([g for g in STAGED if g is not THUMBLESS_PAIR], "stick")
    derived = derive_transition_classes(STAGED, [_rod(STAGED), stick])
    assert derived[4, 18].transition_class is COMPLEX
    # For a pair no object holds, every listed grasp counts.
    assert derive_transition_classes(STAGED, [])[4, 18].rule == INTERMEDIATE_GRASP


def test_probabilities_follow_the_class_of_each_cell() -> None:
    tables = _tables([BOTTLE])
    p = tables.probabilities(PAPER_CLASS_PROBABILITIES)
    expected = np.vectorize(lambda code: PAPER_CLASS_PROBABILITIES[CLASS_OF_CODE[code]])(
        tables.codes)
    np.fill_diagonal(expected[0], 0.0)
    assert_allclose(p, expected)
    with pytest.raises(ValueError, match="easy"):
        tables.probabilities({EASY: 1.5, COMPLEX: 0.2, IMPOSSIBLE: 0.0})


def test_feasibility_matrix_marks_the_impossible_grasps() -> None:
    objects = [
        GraspObject("ball", "Ball", "rounded", "small", frozenset({2}), "no thin part"),
        GraspObject("key", "Key", "flat", "small", frozenset({1, 3}), "too small to wrap"),
    ]
    assert_array_equal(feasibility_matrix(objects, 3), [[True, False, True], [False, True, False]])
    assert feasibility_matrix([], 3).shape == (0, 3)
    with pytest.raises(ValueError, match="grasp 4"):
        feasibility_matrix([GraspObject("a", "A", "flat", "long", frozenset({4}), "")], 3)


def test_part_holds_takes_an_object_without_parts_as_one_piece() -> None:
    whole = GraspObject("a", "A", "flat", "small", frozenset({2}), "")
    parted = GraspObject("b", "B", "rounded", "large", frozenset(), "",
                         (ObjectPart("body", frozenset({1})), ObjectPart("cap", frozenset({2, 3}))))
    holds = part_holds([whole, parted], [1, 2, 3])
    assert holds.shape == (2, 3, 2)
    assert_array_equal(holds[0], [[True, False], [False, False], [True, False]])
    assert_array_equal(holds[1], [[True, False], [False, True], [False, True]])


def test_part_adjacency_is_symmetric() -> None:
    adjacent = part_adjacency([BOTTLE, ROD])
    assert adjacent.shape == (2, 3, 3)
    assert_array_equal(adjacent[0], [[False, True, False], [True, False, True],
                                     [False, True, False]])
    assert not adjacent[1].any()


# A bottle-like object: a wrap of the body (1), a wrap of the neck (2), a fingertip grasp of the
# cap (3) and a fingertip grasp of the neck (4); body, neck and cap in a row.
BODY, NECK, CAP, NECK_TIPS = (
    grasp(1, "power", "palm", "abducted", "2-5", aperture="50-70"),
    grasp(2, "power", "palm", "abducted", "2-5", aperture="8-35"),
    grasp(3, "precision", "pad", "abducted", "2-3", aperture="20-30"),
    grasp(4, "precision", "pad", "abducted", "2-3", aperture="10-30"))
BOTTLE = GraspObject("bottle", "Bottle", "rounded", "large", frozenset(), "", (
    ObjectPart("body", frozenset({1}), frozenset({"neck"})),
    ObjectPart("neck", frozenset({2, 4}), frozenset({"body", "cap"})),
    ObjectPart("cap", frozenset({3}), frozenset({"neck"}))))
ROD = GraspObject("rod", "Rod", "rounded", "long", frozenset({1}), "")


def _tables(objects: list[GraspObject], overrides: dict | None = None,
            object_overrides: dict | None = None):
    """object_classes of the four bottle grasps above."""
    grasps = [BODY, NECK, CAP, NECK_TIPS]
    return object_classes(grasp_ids=[1, 2, 3, 4],
                          derived=derive_transition_classes(grasps, objects),
                          objects=objects, overrides=overrides or {},
                          object_overrides=object_overrides or {})


def _classes(objects: list[GraspObject], overrides: dict | None = None,
             object_overrides: dict | None = None) -> tuple[dict, dict]:
    """Class and rule name by (object id, from, to) for the four grasps above."""
    tables = _tables(objects, overrides, object_overrides)
    cells = [(m, o.id, i, j) for m, o in enumerate(objects) for i in range(4) for j in range(4)
             if i != j]
    return ({(o, i + 1, j + 1): CLASS_OF_CODE[int(tables.codes[m, i, j])]
             for m, o, i, j in cells},
            {(o, i + 1, j + 1): tables.rule_names[tables.rule[m, i, j]] for m, o, i, j in cells})


def test_parts_decide_slides_and_letting_go() -> None:
    classes, rules = _classes([BOTTLE, ROD])
    # Body to neck: the wrap slides along the bottle (one adjustment besides): complex.
    assert (classes["bottle", 1, 2], rules["bottle", 1, 2]) == (COMPLEX, PART_SLIDE)
    # Neck fingertips to the cap: the fingertips walk up: complex.
    assert (classes["bottle", 4, 3], rules["bottle", 4, 3]) == (COMPLEX, PART_SLIDE)
    # Neck wrap to the cap: the slide and two movements besides: impossible.
    assert (classes["bottle", 2, 3], rules["bottle", 2, 3]) == (IMPOSSIBLE, SLIDE_AND_REGRASP)
    # Body to cap: not adjacent, the hand lets go.
    assert (classes["bottle", 1, 3], rules["bottle", 1, 3]) == (IMPOSSIBLE, PARTS_APART)
    # One part: the object-independent class.
    assert rules["bottle", 2, 4] == "palm_to_finger_translation"
    assert rules["rod", 1, 2] == INFEASIBLE_GRASP


def test_the_object_acts_in_a_binary_way() -> None:
    tables = _tables([BOTTLE, ROD])
    same_part = np.einsum("mip,mjp->mij", *[part_holds([BOTTLE, ROD], [1, 2, 3, 4])] * 2)
    both = feasibility_matrix([BOTTLE, ROD], 4)
    for m in range(2):
        for i, j in itertools.permutations(range(4), 2):
            if same_part[m, i, j] and both[m, i] and both[m, j]:
                assert tables.codes[m, i, j] == tables.general[i, j]


def test_overrides_win_by_their_precedence() -> None:
    overrides = {(2, 4): EASY, (1, 3): EASY, (1, 2): EASY}
    object_overrides = {("bottle", 1, 3): COMPLEX, ("rod", 1, 2): EASY}
    classes, rules = _classes([BOTTLE, ROD], overrides, object_overrides)
    assert (classes["rod", 2, 4], rules["rod", 2, 4]) == (EASY, OVERRIDE)
    assert rules["bottle", 1, 2] == PART_SLIDE  # the part rule beats the all-object override
    assert (classes["bottle", 1, 3], rules["bottle", 1, 3]) == (COMPLEX, OBJECT_OVERRIDE)
    assert rules["rod", 1, 2] == INFEASIBLE_GRASP  # nothing makes an impossible grasp possible


def test_the_general_table_is_the_derived_one_with_the_all_object_overrides() -> None:
    tables = object_classes(grasp_ids=[1, 2, 3, 4],
                            derived=derive_transition_classes([BODY, NECK, CAP, NECK_TIPS], []),
                            objects=[], overrides={(1, 2): COMPLEX}, object_overrides={})
    assert tables.codes.shape == (0, 4, 4)
    assert tables.general[0, 1] == CLASS_CODES[COMPLEX]
    assert tables.rule_names[tables.general_rule[0, 1]] == OVERRIDE
    assert tables.general[1, 0] == CLASS_CODES[EASY]


@st.composite
def grasps(draw: st.DrawFn, grasp_id: int) -> Grasp:
    """A random grasp with any attributes of the vocabulary."""
    first = draw(st.integers(2, 5))
    last = draw(st.integers(first, 5))
    fingers = str(first) if first == last else f"{first}-{last}"
    opposition = draw(st.sampled_from(OPPOSITIONS))
    palm = opposition == "palm" and draw(st.booleans())
    posture = "side" if opposition == "side" else draw(st.sampled_from(
        ["curled", "extended"] if palm else [p for p in FINGER_POSTURES if p != "side"]))
    low = draw(st.integers(1, 60))
    return grasp(grasp_id, draw(st.sampled_from(CATEGORIES)), opposition,
                 draw(st.sampled_from(THUMB_POSITIONS)), fingers,
                 draw(st.sampled_from(GRASP_SHAPES)), f"{low}-{low + draw(st.integers(1, 60))}",
                 palm, posture, draw(st.booleans()))


@st.composite
def grasp_lists(draw: st.DrawFn) -> list[Grasp]:
    """2-6 random grasps with ids 1..n."""
    n = draw(st.integers(2, 6))
    return [draw(grasps(k)) for k in range(1, n + 1)]


ADJUSTMENTS = {Movement.SQUEEZE, Movement.PINCH, Movement.INTERDIGITAL_STEP}
DIRECTED = {"palm_to_finger_translation", "thumb_lets_go"}


@settings(deadline=None)
@given(grasps(1), grasps(2))
def test_movements_are_symmetric_and_only_stated_rules_have_a_direction(
    source: Grasp, target: Grasp
) -> None:
    forward, backward = classify_transition(source, target), classify_transition(target, source)
    assert len(forward.movements) == len(backward.movements)
    if not {*forward.movements, *backward.movements} <= ADJUSTMENTS:  # named after the target
        assert Counter(forward.movements) == Counter(backward.movements)
    directed = bool(DIRECTED & {forward.rule, backward.rule})
    assert directed or forward.transition_class is backward.transition_class
    if forward.transition_class is EASY:
        assert len(forward.movements) == 1


def _slow_waypoints(source: Grasp, target: Grasp, others: list[Grasp]) -> set[int]:
    """The grasps reached by a proper subset of the changes, the rest leading on, by trying
    every subset."""
    whole = set(hand_changes(source, target))
    found = set()
    for size in range(1, len(whole)):
        for first in itertools.combinations(whole, size):
            for k in others:
                if k.id in (source.id, target.id):
                    continue
                if (set(hand_changes(source, k)) == set(first)
                        and set(hand_changes(k, target)) == whole - set(first)):
                    found.add(k.id)
    return found


@settings(deadline=None)
@given(grasp_lists())
def test_waypoints_agree_with_trying_every_subset(grasp_list: list[Grasp]) -> None:
    for source, target in itertools.permutations(grasp_list, 2):
        assert set(waypoints(source, target, grasp_list)) == _slow_waypoints(
            source, target, grasp_list)


@st.composite
def labs(draw: st.DrawFn) -> tuple[list[Grasp], list[GraspObject], dict, dict]:
    """Random grasps, objects whose parts split the grasps they hold (some adjacent), and
    overrides."""
    grasp_list = draw(grasp_lists())
    ids = [g.id for g in grasp_list]
    classes = st.sampled_from(list(TransitionClass))
    pairs = st.tuples(st.sampled_from(ids), st.sampled_from(ids)).filter(lambda p: p[0] != p[1])
    objects = []
    for m in range(draw(st.integers(1, 3))):
        part_of = {g: draw(st.integers(-1, 2)) for g in ids}  # -1: impossible on the object
        names = sorted({p for p in part_of.values() if p >= 0})
        links = {frozenset(pair) for pair in itertools.combinations(names, 2)
                 if draw(st.booleans())}
        parts = tuple(ObjectPart(f"p{p}", frozenset(g for g in ids if part_of[g] == p),
                                 frozenset(f"p{q}" for q in names if frozenset({p, q}) in links))
                      for p in names)
        infeasible = frozenset(g for g in ids if part_of[g] < 0)
        objects.append(GraspObject(f"o{m}", f"O{m}", "flat", "small", infeasible, "", parts))
    overrides = draw(st.dictionaries(pairs, classes, max_size=4))
    object_overrides = {(draw(st.sampled_from([o.id for o in objects])), *pair): cls
                        for pair, cls in draw(st.dictionaries(pairs, classes, max_size=4)).items()}
    return grasp_list, objects, overrides, object_overrides


def _slow_cell(derived: dict[tuple[int, int], TransitionRule], grasp_object: GraspObject,
               overrides: dict, object_overrides: dict, source: int,
               target: int) -> tuple[TransitionClass, str]:
    """The documented precedence, one cell at a time."""
    if source in grasp_object.infeasible_grasps or target in grasp_object.infeasible_grasps:
        return IMPOSSIBLE, INFEASIBLE_GRASP
    if (grasp_object.id, source, target) in object_overrides:
        return object_overrides[grasp_object.id, source, target], OBJECT_OVERRIDE
    here, there = grasp_object.part_of(source), grasp_object.part_of(target)
    rule = derived[source, target]
    if grasp_object.parts and here != there:
        if there.name not in here.adjacent:
            return IMPOSSIBLE, PARTS_APART
        if len(rule.movements) == 1 and rule.transition_class is not IMPOSSIBLE:
            return COMPLEX, PART_SLIDE
        return IMPOSSIBLE, SLIDE_AND_REGRASP
    if (source, target) in overrides:
        return overrides[source, target], OVERRIDE
    return rule.transition_class, rule.rule


@settings(max_examples=60, deadline=None)
@given(labs())
def test_object_classes_follow_the_precedence_cell_by_cell(
    lab: tuple[list[Grasp], list[GraspObject], dict, dict],
) -> None:
    grasp_list, objects, overrides, object_overrides = lab
    ids = [g.id for g in grasp_list]
    derived = derive_transition_classes(grasp_list, objects)
    tables = object_classes(grasp_ids=ids, derived=derived, objects=objects,
                            overrides=overrides, object_overrides=object_overrides)
    for m, grasp_object in enumerate(objects):
        for i, source in enumerate(ids):
            for j, target in enumerate(ids):
                if i == j:
                    continue
                cls, rule = _slow_cell(derived, grasp_object, overrides, object_overrides,
                                       source, target)
                assert CLASS_OF_CODE[int(tables.codes[m, i, j])] is cls
                assert tables.rule_names[tables.rule[m, i, j]] == rule
    assert_array_equal(tables.overridden, np.isin(tables.rule, [
        tables.rule_names.index(OVERRIDE), tables.rule_names.index(OBJECT_OVERRIDE)]))


@pytest.mark.parametrize(
    ("source", "target", "words"),
    [
        (PRECISION_SPHERE, PINCH, ("the middle, ring and little fingers lift",)),
        (PINCH, TRIPOD, ("the middle finger is placed",)),
        (TRIPOD, WRITING, ("rolled onto the side of the index",)),
        (ADDUCTION, LATERAL_TRIPOD, ("the thumb is placed (adducted)",)),
        (LATERAL_TRIPOD, ADDUCTION, ("the thumb lets go",)),
        (WRAP, WRAP_ADDUCTED, ("the thumb is repositioned alongside (adducted)",)),
        (LATERAL, TIP, ("rolled off the side of the index",
                        "the contact moves to the fingertips")),
        (WRAP_ADDUCTED, PARALLEL, ("the palm lets go", "the fingers extend flat")),
        (WRAP, grasp(18, "power", "palm", "abducted", "2-5"),
         ("the grip adjusts to another size or shape",)),
    ],
)
def test_each_change_says_what_the_hand_does(source: Grasp, target: Grasp,
                                             words: tuple[str, ...]) -> None:
    assert classify_transition(source, target).changes == words
