"""The cells, affordances and plans a blind review named, each with the reason the
shipped facts give; seed_data/README.md and seed_data/review/ hold the reviews themselves."""

from __future__ import annotations

import pytest

from app.model.planning.orders import first_plans
from app.model.taxonomy import CLASS_OF_CODE, TransitionClass
from app.services.experiments import SeedLab

EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE


@pytest.fixture(scope="module")
def lab() -> SeedLab:
    return SeedLab.load()


def cell(lab: SeedLab, object_id: str, source: int, target: int) -> tuple[TransitionClass, str]:
    """The class of source -> target on an object and the rule that decided it."""
    tables = lab.seed.object_classes
    index = (lab.object_index(object_id), source - 1, target - 1)
    return CLASS_OF_CODE[int(tables.codes[index])], tables.rule_names[tables.rule[index]]


def first_plan(lab: SeedLab, object_id: str, start: int, goal: int) -> list[int]:
    """The initial policy's first plan in the default (policy) order, as grasp ids."""
    chains, _ = first_plans(lab.model, "initial", "policy", lab.object_index(object_id))
    return lab.grasp_ids([g for g in chains[goal - 1, start - 1] if g >= 0])


#: (object, from, to, class, rule, why): every cell the review named.
CELLS = [
    ("key", 9, 14, EASY, "single_movement", "the middle finger is placed: one movement, "
     "whatever grasp (33) shares attributes with both"),
    ("pen", 9, 14, EASY, "single_movement", "as on the key"),
    ("bottle", 9, 14, EASY, "single_movement", "as on the key, on the neck and cap"),
    ("pen", 14, 20, EASY, "single_movement", "one radial roll onto the middle finger's side"),
    ("pen", 20, 14, EASY, "single_movement", "the roll back"),
    ("pen", 20, 21, EASY, "single_movement", "the ring finger is placed; 23 is no stop"),
    ("pen", 21, 20, EASY, "single_movement", "the ring finger lifts"),
    ("ladle", 21, 20, EASY, "single_movement", "the same class as on the pen: the object "
     "acts in a binary way"),
    ("pen", 16, 25, EASY, "single_movement", "the middle finger comes under the pen"),
    ("ladle", 27, 8, EASY, "single_movement", "the ring finger lifts"),
    ("ladle", 9, 27, EASY, "single_movement", "middle and ring placed together"),
    ("pen", 23, 25, EASY, "single_movement", "placing the thumb on an Adduction Grip only "
     "adds a hold"),
    ("pen", 23, 29, COMPLEX, "several_movements", "kept: the thumb is placed and the middle "
     "finger lets go, two movements"),
    ("pen", 23, 32, COMPLEX, "several_movements", "kept, as 23 -> 29"),
    ("pen", 25, 23, COMPLEX, "thumb_lets_go", "the thumb leaves the pen between two fingers"),
    ("bottle", 3, 2, COMPLEX, "part_slide", "body to neck: the hand slides along the bottle "
     "with its grip loosened, a slide every person makes"),
    ("bottle", 2, 3, COMPLEX, "part_slide", "the slide back"),
    ("bottle", 8, 14, EASY, "single_movement", "the neck and the cap are one cylinder for the "
     "hand: the fingertips walk along it"),
    ("bottle", 3, 9, IMPOSSIBLE, "slide_and_regrasp", "the slide to the neck and two movements "
     "besides while the grip is loose"),
    ("mug_body", 1, 12, IMPOSSIBLE, "parts_apart", "the side wrap and the top: not adjacent, "
     "the hand must let go"),
    ("pen", 9, 16, EASY, "single_movement", "the key-grip roll: the thumb goes with it"),
    ("pen", 16, 24, COMPLEX, "several_movements", "the roll and the contact moving to the tips"),
    ("mug_body", 1, 6, COMPLEX, "part_slide", "the hand slides up the wall onto the rim"),
    ("mug_body", 1, 4, EASY, "single_movement", "the thumb adducts: one wrap size per part, "
     "no Medium Wrap on the 80 mm mug"),
    ("ball", 11, 26, COMPLEX, "several_movements", "the palm lets go and the little finger "
     "lifts: two movements, a direct move"),
    ("ball", 13, 11, EASY, "single_movement", "finger-to-palm"),
    ("ball", 11, 13, EASY, "single_movement", "the ball stays enclosed by the fingers"),
    ("mug_handle", 15, 16, COMPLEX, "several_movements", "the teacup grip from the hook: "
     "direct"),
    ("book", 30, 18, COMPLEX, "flat_on_palm", "the book lies on the flat palm for a moment"),
]


@pytest.mark.parametrize(("object_id", "source", "target", "cls", "rule", "why"), CELLS,
                         ids=[f"{c[0]}-{c[1]}-{c[2]}" for c in CELLS])
def test_a_reviewed_cell(lab: SeedLab, object_id: str, source: int, target: int,
                         cls: TransitionClass, rule: str, why: str) -> None:
    assert cell(lab, object_id, source, target) == (cls, rule), why


#: (object, grasps ruled out, grasps allowed, why): the affordances the review named.
AFFORDANCES = [
    ("ball", {24, 33}, {9, 11, 13, 14, 26, 27, 28}, "the tip pinches cannot open to 66 mm; the "
     "pads hold a light ball"),
    ("key", {27}, {16, 24}, "four fingertips do not fit a 25 mm key"),
    ("book", {9, 14, 16, 24, 27, 33}, {6, 7, 8, 18, 22, 30},
     "25 mm and 400 g: too thick for the tips and side grips, too heavy for a few fingertips"),
    ("mug_handle", {3, 4, 24}, {2}, "a 12 mm handle takes the small wrap; tips cannot carry "
     "the hanging mug"),
    ("ladle", {3, 4, 24}, {2, 22}, "as the mug handle; 22 as on the pen"),
    ("pen", {4}, {2}, "a 9 mm pen takes the small wrap"),
    ("bottle", {1, 10, 12, 16, 24, 26, 33}, {3, 4, 9, 14, 27},
     "a 66 mm body takes the medium wrap; the 26-28 mm neck and cap no disk, tip pinch or side "
     "grip (a lateral pinch holds thin parts up to 20 mm; the cap is pinched with the pads, 9)"),
    ("phone", {3, 24}, {4}, "the phone lies in the palm with the thumb along its edge; no wrap "
     "of an 8 mm slab"),
    ("mug_body", {3, 24, 26, 27}, {1, 4, 10, 12}, "80 mm: the large wrap, the adducted thumb "
     "of a beer mug, the disks"),
]


@pytest.mark.parametrize(("object_id", "out", "allowed", "why"), AFFORDANCES,
                         ids=[a[0] for a in AFFORDANCES])
def test_a_reviewed_affordance(lab: SeedLab, object_id: str, out: set[int], allowed: set[int],
                               why: str) -> None:
    infeasible = lab.seed.objects[lab.object_index(object_id)].infeasible_grasps
    assert out <= infeasible and not allowed & infeasible, why


#: (object, start, goal, first plan, why): the plans the review named.
PLANS = [
    ("pen", 14, 20, [14, 20], "one roll, not through 8"),
    ("pen", 2, 20, [2, 20], "a direct complex move, not through 23"),
    ("mug_handle", 2, 31, [2, 19, 31], "rechecked: the palm lets go with the fingers through "
     "the loop (19, one movement), then three fingers leave it; the direct move combines the "
     "two"),
    ("ball", 13, 14, [13, 14], "two fingers lift, 33 is not on the ball"),
    ("ball", 11, 14, [11, 13, 14], "out to the fingertips, then two fingers lift"),
    ("bottle", 3, 2, [3, 2], "the slide from body to neck has a plan"),
    ("bottle", 14, 2, [14, 2], "a tripod round the neck closes into a fist there, no detour"),
    ("ladle", 17, 20, [17, 20], "the knife grip to the pen grip in one go, not a detour "
     "through the fist"),
    ("mug_body", 1, 9, [1, 6, 9], "up the wall to the rim, then three fingers lift"),
]


@pytest.mark.parametrize(("object_id", "start", "goal", "plan", "why"), PLANS,
                         ids=[f"{p[0]}-{p[1]}-{p[2]}" for p in PLANS])
def test_a_reviewed_first_plan(lab: SeedLab, object_id: str, start: int, goal: int,
                               plan: list[int], why: str) -> None:
    assert first_plan(lab, object_id, start, goal) == plan, why


def test_no_first_plan_jumps_between_parts(lab: SeedLab) -> None:
    """Every step of every first plan stays on a part or slides to an adjacent one."""
    for o in lab.seed.objects:
        if len(o.parts) < 2:
            continue
        chains, _ = first_plans(lab.model, "initial", "policy", lab.object_index(o.id))
        for chain in chains.reshape(-1, chains.shape[-1]):
            grasps = lab.grasp_ids([g for g in chain if g >= 0])
            for a, b in zip(grasps, grasps[1:]):
                here, there = o.part_of(a), o.part_of(b)
                assert here == there or there.name in here.adjacent, (o.id, grasps)
