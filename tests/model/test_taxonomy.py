"""The grasp attributes, the in-hand movements, each transition rule, the intermediate grasps
and every object's classes (III-A.1)."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from app.model.taxonomy import (
    APERTURES,
    CATEGORIES,
    CLASS_CODES,
    CLASS_OF_CODE,
    GRASP_SHAPES,
    INFEASIBLE_GRASP,
    INTERMEDIATE_GRASP,
    NO_SHARED_PART,
    OBJECT_OVERRIDE,
    OPPOSITIONS,
    OVERRIDE,
    PAPER_CLASS_PROBABILITIES,
    RULES,
    THUMB_POSITIONS,
    Grasp,
    GraspObject,
    Movement,
    ObjectPart,
    TransitionClass,
    TransitionRule,
    classify_transition,
    contact_break,
    derive_transition_classes,
    feasibility_matrix,
    grasp_id,
    grasp_index,
    intermediate_grasps,
    lies_between,
    movements_between,
    object_classes,
    palm_to_finger_translation,
    part_holds,
    several_movements,
    single_movement,
    unstable_thumb,
    vf2_digits,
)

EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE
SLIDE, ROLL, GAIT = Movement.PALMAR_SLIDE, Movement.RADIAL_ROLL, Movement.FINGER_GAITING


def grasp(
    grasp_id: int, category: str, opposition: str, thumb: str, virtual_fingers: str,
    shape: str = "cylinder", aperture: str = "small", palm_contact: bool | None = None,
) -> Grasp:
    """A hand-made grasp named after its id; the palm touches in palm opposition by default."""
    palm = opposition == "palm" if palm_contact is None else palm_contact
    return Grasp(grasp_id, f"g{grasp_id}", category, opposition, thumb, virtual_fingers, shape,
                 aperture, palm)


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
PARALLEL = grasp(6, "precision", "pad", "adducted", "2-5")  # like Parallel Extension
LATERAL = grasp(7, "intermediate", "side", "adducted", "2")
WRITING = grasp(8, "precision", "side", "abducted", "3")  # like Writing Tripod
POWER_PAD = grasp(9, "power", "pad", "abducted", "2-5")  # like Extension Type
RING_MIDDLE = grasp(10, "precision", "pad", "abducted", "3-4")  # no finger shared with PINCH
EXTENSION = grasp(11, "power", "palm", "adducted", "3-5 (2)")  # like Index Finger Extension
HOOK = grasp(12, "power", "palm", "adducted", "2-5", palm_contact=False)  # like Fixed Hook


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
    ("category", "opposition", "thumb", "shape", "aperture", "message"),
    [("strong", "pad", "abducted", "disk", "small", "category"),
     ("power", "tip", "abducted", "disk", "small", "opposition"),
     ("power", "pad", "up", "disk", "small", "thumb"),
     ("power", "pad", "abducted", "cube", "small", "object_shape"),
     ("power", "pad", "abducted", "disk", "huge", "aperture")],
)
def test_grasp_rejects_values_outside_the_vocabulary(
    category: str, opposition: str, thumb: str, shape: str, aperture: str, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        grasp(1, category, opposition, thumb, "2-5", shape, aperture)


def test_only_a_palm_grasp_can_touch_the_palm() -> None:
    with pytest.raises(ValueError, match="palm_contact"):
        grasp(1, "precision", "pad", "abducted", "2-5", palm_contact=True)


def test_grasp_object_rejects_shapes_sizes_and_parts_held_by_impossible_grasps() -> None:
    with pytest.raises(ValueError, match="shape"):
        GraspObject("x", "X", "square", "small", frozenset(), "")
    with pytest.raises(ValueError, match="size"):
        GraspObject("x", "X", "flat", "huge", frozenset(), "")
    with pytest.raises(ValueError, match=r"part 'cap' is held by grasps \[2\]"):
        GraspObject("x", "X", "flat", "small", frozenset({2}), "",
                    (ObjectPart("cap", frozenset({1, 2})),))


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
        # From the palm into the flexed fingers: the slide, no squeeze (they stay flexed).
        (WRAP, POWER_PAD, (SLIDE,)),
        # The hooked object already lies on the fingers: no slide to the pads or the side.
        (HOOK, PARALLEL, (Movement.PINCH,)),
        (HOOK, LATERAL, (ROLL, GAIT)),
        (HOOK, WRAP_ADDUCTED, (SLIDE,)),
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


def test_unstable_thumb_needs_the_thumb_to_oppose() -> None:
    assert decide(PRISMATIC, PARALLEL) == (COMPLEX, "unstable_thumb")
    assert decide(PINCH, LATERAL) == (COMPLEX, "unstable_thumb")
    # With the palm holding the object the thumb moves freely: one easy gaiting.
    assert unstable_thumb(WRAP, WRAP_ADDUCTED, (GAIT,)) is None
    assert decide(WRAP, WRAP_ADDUCTED) == (EASY, "single_movement")
    # The hook's object hangs on the fingers, not in the palm: the thumb's change is unstable.
    assert decide(HOOK, POWER_PAD) == (COMPLEX, "unstable_thumb")


def test_palm_to_finger_translation_is_complex_and_its_reverse_easy() -> None:
    assert decide(WRAP, PRISMATIC) == (COMPLEX, "palm_to_finger_translation")
    assert decide(PRISMATIC, WRAP) == (EASY, "single_movement")
    assert palm_to_finger_translation(WRAP, POWER_PAD, (SLIDE,)) is COMPLEX
    assert palm_to_finger_translation(HOOK, PARALLEL, (Movement.PINCH,)) is None
    assert palm_to_finger_translation(WRAP, WRAP_ADDUCTED, (GAIT,)) is None


def test_single_and_several_movements() -> None:
    assert single_movement(WRAP, PRISMATIC, (SLIDE,)) is EASY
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


def _between(grasps: list[Grasp], source: Grasp, target: Grasp) -> list[int]:
    """Ids of the grasps between source and target."""
    return intermediate_grasps(grasps)[source.id, target.id]


def test_the_aperture_is_passed_through() -> None:
    large = grasp(1, "power", "palm", "abducted", "2-5", aperture="large")
    medium = grasp(2, "power", "palm", "abducted", "2-5", aperture="medium")
    small = grasp(3, "power", "palm", "abducted", "2-5", aperture="small")
    sphere = grasp(4, "power", "palm", "abducted", "2-5", "sphere", "medium")
    grasps = [large, medium, small, sphere]
    assert _between(grasps, large, small) == (2,)
    assert _between(grasps, small, large) == (2,)
    assert _between(grasps, large, medium) == ()
    # A sphere grasp is no step between two cylinder grasps, whatever its aperture.
    assert 4 not in _between(grasps, large, small)


def test_the_object_passes_the_pads_between_palm_and_side() -> None:
    palm = grasp(1, "power", "palm", "adducted", "2", aperture="tiny")
    pad = grasp(2, "intermediate", "pad", "adducted", "2", aperture="tiny")
    side = grasp(3, "intermediate", "side", "adducted", "2", aperture="tiny")
    assert _between([palm, pad, side], palm, side) == (2,)
    assert _between([palm, pad, side], pad, side) == ()


def test_the_category_must_lie_between() -> None:
    power = grasp(1, "power", "palm", "abducted", "2-5", aperture="large")
    precision = grasp(2, "precision", "pad", "abducted", "2-5", aperture="medium")
    power_pad = grasp(3, "power", "pad", "abducted", "2-5", aperture="medium")
    # Power to power: a precision grasp is not on the way.
    assert _between([power, precision, power_pad], power, power_pad) == ()
    assert _between([power, precision, power_pad], power, precision) == (3,)


def test_fingers_change_together_so_a_third_set_is_not_on_the_way() -> None:
    five = grasp(1, "precision", "pad", "abducted", "2-5", "sphere", "medium")
    four = grasp(2, "precision", "pad", "abducted", "2-4", "sphere", "medium")
    two = grasp(3, "precision", "pad", "abducted", "2-3", "sphere", "small")
    two_medium = grasp(4, "precision", "pad", "abducted", "2-3", "sphere", "medium")
    grasps = [five, four, two, two_medium]
    assert _between(grasps, five, two) == (4,)  # the fingers of `two`, the aperture of `five`
    assert 2 not in _between(grasps, five, two)


def test_unordered_attributes_must_be_one_ends() -> None:
    abducted = grasp(1, "precision", "pad", "abducted", "2", "flat", "small")
    adducted = grasp(2, "precision", "pad", "adducted", "2", "flat", "tiny")
    corner = grasp(3, "precision", "pad", "adducted", "2", "flat", "small")
    other = grasp(4, "precision", "pad", "adducted", "2", "disk", "small")
    assert _between([abducted, adducted, corner, other], abducted, adducted) == (3,)


def test_a_grasp_with_an_ends_attributes_is_not_between() -> None:
    first = grasp(1, "power", "palm", "abducted", "2-5", aperture="large")
    twin = grasp(2, "power", "palm", "abducted", "2-5", aperture="large")
    last = grasp(3, "power", "palm", "abducted", "2-5", aperture="small")
    assert _between([first, twin, last], first, last) == ()
    assert not lies_between([first, twin, last])[:, :, :].diagonal(axis1=0, axis2=2).any()


def test_derive_gives_every_ordered_pair_its_direct_class_and_intermediates() -> None:
    grasps = [WRAP, PRISMATIC, TRIPOD, WRITING]
    derived = derive_transition_classes(grasps)
    assert set(derived) == {(a.id, b.id) for a in grasps for b in grasps if a.id != b.id}
    assert derived[3, 1].transition_class is EASY
    assert derived[1, 3].rule == "palm_to_finger_translation"
    assert derived[1, 8].intermediates == (3, 4)
    assert all(rule.intermediates == intermediate_grasps(grasps)[pair]
               for pair, rule in derived.items())


def test_probabilities_follow_the_class_of_each_cell() -> None:
    tables = object_classes(grasp_ids=[1, 2, 3, 4],
                            derived=derive_transition_classes([BODY, NECK, CAP, BETWEEN]),
                            objects=[BOTTLE], overrides={}, object_overrides={})
    p = tables.probabilities(PAPER_CLASS_PROBABILITIES)
    expected = np.vectorize(lambda code: PAPER_CLASS_PROBABILITIES[CLASS_OF_CODE[code]])(
        tables.codes)
    np.fill_diagonal(expected[0], 0.0)
    assert_allclose(p, expected)
    assert p[0, 3, 2] == 0.8 and p[0, 0, 2] == 0.0  # 4 -> 3 easy, 1 -> 3 no shared part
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


# A bottle-like object: a wrap of the body (1), a wrap of the neck (2), a pinch of the cap (3)
# and a grasp between the neck wrap and the cap pinch (4) that holds the neck only.
BODY, NECK, CAP, BETWEEN = (grasp(1, "power", "palm", "abducted", "2-5", aperture="large"),
                            grasp(2, "power", "palm", "abducted", "2-5", aperture="small"),
                            grasp(3, "precision", "pad", "abducted", "2-5", aperture="tiny"),
                            grasp(4, "precision", "pad", "abducted", "2-5", aperture="small"))
BOTTLE = GraspObject("bottle", "Bottle", "rounded", "large", frozenset(), "", (
    ObjectPart("body", frozenset({1})), ObjectPart("neck", frozenset({2, 4})),
    ObjectPart("cap", frozenset({3, 4}))))
ROD = GraspObject("rod", "Rod", "rounded", "long", frozenset({1}), "")


def _classes(objects: list[GraspObject], overrides: dict | None = None,
             object_overrides: dict | None = None) -> tuple[dict, dict]:
    """Class and rule name by (object id, from, to) for the four grasps above."""
    grasps = [BODY, NECK, CAP, BETWEEN]
    tables = object_classes(grasp_ids=[1, 2, 3, 4], derived=derive_transition_classes(grasps),
                            objects=objects, overrides=overrides or {},
                            object_overrides=object_overrides or {})
    cells = [(m, o.id, i, j) for m, o in enumerate(objects) for i in range(4) for j in range(4)
             if i != j]
    return ({(o, i + 1, j + 1): CLASS_OF_CODE[int(tables.codes[m, i, j])]
             for m, o, i, j in cells},
            {(o, i + 1, j + 1): tables.rule_names[tables.rule[m, i, j]] for m, o, i, j in cells})


def test_object_rules_decide_parts_intermediates_and_infeasible_grasps() -> None:
    classes, rules = _classes([BOTTLE, ROD])
    assert rules["bottle", 1, 3] == NO_SHARED_PART and classes["bottle", 1, 3] is IMPOSSIBLE
    assert rules["bottle", 2, 4] == "palm_to_finger_translation"
    assert rules["bottle", 4, 3] == "single_movement"  # both hold the cap
    # 2 -> 3: 4 lies between and holds the cap and the neck, but 2 holds only the neck.
    assert rules["bottle", 2, 3] == NO_SHARED_PART
    # On the rod (one piece, grasp 1 impossible) 4 lies between 2 and 3 and holds the rod.
    assert rules["rod", 2, 3] == INTERMEDIATE_GRASP and classes["rod", 2, 3] is IMPOSSIBLE
    assert rules["rod", 1, 2] == INFEASIBLE_GRASP


def test_an_intermediate_grasp_the_object_cannot_take_is_not_passed_through() -> None:
    lid = GraspObject("lid", "Lid", "flat", "small", frozenset({1, 4}), "")
    _, rules = _classes([lid])
    assert rules["lid", 2, 3] == "palm_to_finger_translation"


def test_overrides_win_by_their_precedence() -> None:
    overrides = {(2, 3): EASY, (1, 3): EASY, (1, 2): COMPLEX}
    object_overrides = {("bottle", 1, 3): COMPLEX, ("rod", 1, 2): EASY}
    classes, rules = _classes([BOTTLE, ROD], overrides, object_overrides)
    assert (classes["rod", 2, 3], rules["rod", 2, 3]) == (EASY, OVERRIDE)  # beats intermediate
    assert rules["bottle", 1, 2] == NO_SHARED_PART  # beats the all-object override
    assert (classes["bottle", 1, 3], rules["bottle", 1, 3]) == (COMPLEX, OBJECT_OVERRIDE)
    assert rules["rod", 1, 2] == INFEASIBLE_GRASP  # nothing makes an impossible grasp possible


def test_the_general_table_is_an_object_taking_every_grasp() -> None:
    grasps = [BODY, NECK, CAP, BETWEEN]
    tables = object_classes(grasp_ids=[1, 2, 3, 4], derived=derive_transition_classes(grasps),
                            objects=[], overrides={(1, 2): COMPLEX}, object_overrides={})
    assert tables.codes.shape == (0, 4, 4)
    assert tables.general[1, 2] == CLASS_CODES[IMPOSSIBLE]  # 4 lies between 2 and 3
    assert tables.general[0, 1] == CLASS_CODES[COMPLEX]


@st.composite
def grasps(draw: st.DrawFn, grasp_id: int) -> Grasp:
    """A random grasp with any attributes of the vocabulary."""
    first = draw(st.integers(2, 5))
    last = draw(st.integers(first, 5))
    fingers = str(first) if first == last else f"{first}-{last}"
    opposition = draw(st.sampled_from(OPPOSITIONS))
    return grasp(grasp_id, draw(st.sampled_from(CATEGORIES)), opposition,
                 draw(st.sampled_from(THUMB_POSITIONS)), fingers,
                 draw(st.sampled_from(GRASP_SHAPES)), draw(st.sampled_from(APERTURES)),
                 opposition == "palm" and draw(st.booleans()))


@st.composite
def grasp_lists(draw: st.DrawFn) -> list[Grasp]:
    """2-6 random grasps with ids 1..n."""
    n = draw(st.integers(2, 6))
    return [draw(grasps(k)) for k in range(1, n + 1)]


ADJUSTMENTS = {Movement.SQUEEZE, Movement.PINCH, Movement.INTERDIGITAL_STEP}


@settings(deadline=None)
@given(grasps(1), grasps(2))
def test_movements_are_symmetric_and_only_the_translation_has_a_direction(
    source: Grasp, target: Grasp
) -> None:
    forward, backward = classify_transition(source, target), classify_transition(target, source)
    assert len(forward.movements) == len(backward.movements)
    if not {*forward.movements, *backward.movements} <= ADJUSTMENTS:  # named after the target
        assert Counter(forward.movements) == Counter(backward.movements)
    directed = "palm_to_finger_translation" in (forward.rule, backward.rule)
    assert directed or forward.transition_class is backward.transition_class
    if forward.transition_class is EASY:
        assert len(forward.movements) == 1


def _slow_between(source: Grasp, target: Grasp, k: Grasp) -> bool:
    """lies_between, spelled out attribute by attribute."""
    def inside(scale: tuple[str, ...], a: str, b: str, c: str) -> bool:
        low, high = sorted((scale.index(a), scale.index(b)))
        return low <= scale.index(c) <= high

    def attributes(g: Grasp) -> tuple[object, ...]:
        return (g.category, g.opposition, g.aperture, g.thumb, g.object_shape, g.palm_contact,
                g.fingers)

    return (inside(CATEGORIES, source.category, target.category, k.category)
            and inside(OPPOSITIONS, source.opposition, target.opposition, k.opposition)
            and inside(APERTURES, source.aperture, target.aperture, k.aperture)
            and all(getattr(k, a) in (getattr(source, a), getattr(target, a))
                    for a in ("thumb", "object_shape", "palm_contact", "fingers"))
            and attributes(k) not in (attributes(source), attributes(target)))


@settings(deadline=None)
@given(grasp_lists())
def test_lies_between_agrees_with_the_attribute_by_attribute_reading(grasps: list[Grasp]) -> None:
    between = lies_between(grasps)
    for i, source in enumerate(grasps):
        for j, target in enumerate(grasps):
            for k, other in enumerate(grasps):
                assert between[i, j, k] == _slow_between(source, target, other)
    assert_array_equal(between, between.transpose(1, 0, 2))


@st.composite
def labs(draw: st.DrawFn) -> tuple[list[Grasp], list[GraspObject], dict, dict]:
    """Random grasps, objects with or without parts, and overrides."""
    grasp_list = draw(grasp_lists())
    ids = [g.id for g in grasp_list]
    classes = st.sampled_from(list(TransitionClass))
    pairs = st.tuples(st.sampled_from(ids), st.sampled_from(ids)).filter(lambda p: p[0] != p[1])
    objects = []
    for m in range(draw(st.integers(1, 3))):
        parts = tuple(ObjectPart(f"p{p}", frozenset(draw(st.sets(st.sampled_from(ids),
                                                                  min_size=1))))
                      for p in range(draw(st.integers(0, 3))))
        held = frozenset().union(*(p.grasps for p in parts)) if parts else frozenset(
            draw(st.sets(st.sampled_from(ids))))
        infeasible = frozenset(ids) - held if parts else held
        objects.append(GraspObject(f"o{m}", f"O{m}", "flat", "small", infeasible, "", parts))
    overrides = draw(st.dictionaries(pairs, classes, max_size=4))
    object_overrides = {(draw(st.sampled_from([o.id for o in objects])), *pair): cls
                        for pair, cls in draw(st.dictionaries(pairs, classes, max_size=4)).items()}
    return grasp_list, objects, overrides, object_overrides


def _slow_cell(grasp_list: list[Grasp], derived: dict[tuple[int, int], TransitionRule],
               grasp_object: GraspObject, overrides: dict, object_overrides: dict,
               source: int, target: int) -> tuple[TransitionClass, str]:
    """The documented precedence, one cell at a time."""
    pieces = ([set(p.grasps) for p in grasp_object.parts] or
              [{g.id for g in grasp_list} - grasp_object.infeasible_grasps])
    shared = [p for p in pieces if source in p and target in p]
    if source in grasp_object.infeasible_grasps or target in grasp_object.infeasible_grasps:
        return IMPOSSIBLE, INFEASIBLE_GRASP
    if (grasp_object.id, source, target) in object_overrides:
        return object_overrides[grasp_object.id, source, target], OBJECT_OVERRIDE
    if not shared:
        return IMPOSSIBLE, NO_SHARED_PART
    if (source, target) in overrides:
        return overrides[source, target], OVERRIDE
    rule = derived[source, target]
    if any(k in part for k in rule.intermediates for part in shared):
        return IMPOSSIBLE, INTERMEDIATE_GRASP
    return rule.transition_class, rule.rule


@settings(max_examples=60, deadline=None)
@given(labs())
def test_object_classes_follow_the_precedence_cell_by_cell(
    lab: tuple[list[Grasp], list[GraspObject], dict, dict],
) -> None:
    grasp_list, objects, overrides, object_overrides = lab
    ids = [g.id for g in grasp_list]
    derived = derive_transition_classes(grasp_list)
    tables = object_classes(grasp_ids=ids, derived=derived, objects=objects,
                            overrides=overrides, object_overrides=object_overrides)
    for m, grasp_object in enumerate(objects):
        for i, source in enumerate(ids):
            for j, target in enumerate(ids):
                if i == j:
                    continue
                cls, rule = _slow_cell(grasp_list, derived, grasp_object, overrides,
                                       object_overrides, source, target)
                assert CLASS_OF_CODE[int(tables.codes[m, i, j])] is cls
                assert tables.rule_names[tables.rule[m, i, j]] == rule
    overridden = tables.overridden
    assert_array_equal(overridden, np.isin(tables.rule, [tables.rule_names.index(OVERRIDE),
                                                          tables.rule_names.index(
                                                              OBJECT_OVERRIDE)]))
