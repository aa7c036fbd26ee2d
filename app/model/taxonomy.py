"""The Feix grasp taxonomy, the paper's objects and the expert transition classes (II, III-A.1).

The canonical grasps g_1..g_N (eq. 1, N = 33) are the Feix taxonomy; the objects o_1..o_M
(eq. 3) are prototypes whose influence is binary: a grasp is possible on them or not (III-A.1,
second step). An expert sorts every transition g_i -> g_j into three classes (III-A.1):
impossible (p_ij = 0: "any tentative of transition uses an intermediate grasp (as defined in
the grasps list), or the object and hand contact is stopped"), easy (a single action,
p_ij = 0.8) or complex (two actions or more, or an unstable moment, p_ij = 0.2). Here that
judgement is written as explicit rules on the grasps' attributes, so that a reviewer can check
each of them:

1. `movements_between` lists the in-hand movements of Elliott and Connolly (the paper's [15])
   plus finger gaiting that a transition takes, one per attribute that changes.
2. `RULES` turns them into the class of the direct transition; the first rule that decides
   wins (`derive_transition_classes`).
3. `lies_between` finds the listed grasps between two grasps in every attribute: the hand
   passes through them, so the direct transition "uses an intermediate grasp".
4. `object_classes` gives every object its classes: the expert's overrides and the object
   rules (a grasp impossible on the object, two grasps holding no part in common, an
   intermediate grasp on a part both hold) over the direct classes.

Grasp ids are 1-based as in the taxonomy; arrays use index = id - 1 (`grasp_index`).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

#: Feix's types, ordered: intermediate grasps share power and precision elements equally.
CATEGORIES = ("power", "intermediate", "precision")
#: Feix's opposition types, ordered: between palm and side the object passes the finger pads.
OPPOSITIONS = ("palm", "pad", "side")
THUMB_POSITIONS = ("abducted", "adducted")
#: The object shape a grasp is made for (Cutkosky's object-geometry branches, grasps.csv).
GRASP_SHAPES = ("cylinder", "disk", "sphere", "flat", "loop")
#: The hand's opening a grasp is made for, ordered (grasps.csv states the widths).
APERTURES = ("tiny", "small", "medium", "large")
#: Object shapes and sizes of the paper's reference [13] (II).
SHAPES = ("flat", "rounded")
SIZES = ("small", "long", "large")

#: VF2 digits, optionally followed by the VF3 digits in parentheses (double: sometimes used).
_VIRTUAL_FINGERS = re.compile(r"^([1-5])(?:-([1-5]))?(?: \(\(?[1-5](?:-[1-5])?\)?\))?$")
_INDEX = 2
_FINGERS = (2, 3, 4, 5)


def grasp_index(grasp_id: int) -> int:
    """Given a 1-based grasp id, return its array index (id - 1)."""
    if grasp_id < 1:
        raise ValueError(f"grasp ids start at 1, got {grasp_id}")
    return grasp_id - 1


def grasp_id(index: int) -> int:
    """Given an array index, return the 1-based grasp id (index + 1)."""
    if index < 0:
        raise ValueError(f"array indices start at 0, got {index}")
    return index + 1


def vf2_digits(virtual_fingers: str) -> frozenset[int]:
    """Given a Feix virtual-finger field such as "2-5" or "3-5 (2)", return the VF2 digits."""
    match = _VIRTUAL_FINGERS.match(virtual_fingers)
    if match is None:
        raise ValueError(
            f"virtual fingers {virtual_fingers!r} are not like '2', '2-5' or '2-5 (1)'"
        )
    first = int(match.group(1))
    last = int(match.group(2) or first)
    if not 2 <= first <= last:
        raise ValueError(f"VF2 {virtual_fingers!r} must be fingers 2..5 in increasing order")
    return frozenset(range(first, last + 1))


def _check_choice(field: str, value: str, allowed: tuple[str, ...]) -> None:
    """Raise ValueError unless value is one of allowed."""
    if value not in allowed:
        raise ValueError(f"{field} {value!r} is not one of {', '.join(allowed)}")


@dataclass(frozen=True)
class Grasp:
    """A canonical grasp g_i of the Feix taxonomy (eq. 1) with the object shape and hand
    opening it is made for and whether the palm touches the object (grasps.csv)."""

    id: int
    name: str
    category: str
    opposition: str
    thumb: str
    virtual_fingers: str
    object_shape: str
    aperture: str
    palm_contact: bool

    def __post_init__(self) -> None:
        """Reject attribute values outside the taxonomy's vocabulary."""
        if self.id < 1:
            raise ValueError(f"grasp id {self.id} must be >= 1")
        _check_choice("category", self.category, CATEGORIES)
        _check_choice("opposition", self.opposition, OPPOSITIONS)
        _check_choice("thumb", self.thumb, THUMB_POSITIONS)
        _check_choice("object_shape", self.object_shape, GRASP_SHAPES)
        _check_choice("aperture", self.aperture, APERTURES)
        vf2_digits(self.virtual_fingers)
        if self.palm_contact and self.opposition != "palm":
            raise ValueError(f"palm_contact needs palm opposition, not {self.opposition}")

    @property
    def fingers(self) -> frozenset[int]:
        """Fingers (2 = index .. 5 = little) holding the object: VF2, plus the index in side
        opposition, where it always touches (its side is VF2, or its pad joins VF1)."""
        digits = vf2_digits(self.virtual_fingers)
        return digits | {_INDEX} if self.opposition == "side" else digits

    @property
    def is_power_pad(self) -> bool:
        """Whether the object is pressed into flexed fingers without the palm (power, pad)."""
        return self.category == "power" and self.opposition == "pad"


@dataclass(frozen=True)
class ObjectPart:
    """A part of an object (a bottle's neck, a mug's rim) and the grasp ids that hold it."""

    name: str
    grasps: frozenset[int]


@dataclass(frozen=True)
class GraspObject:
    """A prototype object o_m (eq. 3) with the grasps impossible on it (III-A.1) and its
    parts; an object without parts is held as one piece."""

    id: str
    name: str
    shape: str
    size: str
    infeasible_grasps: frozenset[int]
    rationale: str
    parts: tuple[ObjectPart, ...] = ()

    def __post_init__(self) -> None:
        """Reject shapes and sizes outside the classes of [13], and parts held by a grasp
        impossible on the object."""
        _check_choice("shape", self.shape, SHAPES)
        _check_choice("size", self.size, SIZES)
        for part in self.parts:
            clash = part.grasps & self.infeasible_grasps
            if clash:
                raise ValueError(f"part {part.name!r} is held by grasps {sorted(clash)}, "
                                 f"which are impossible on {self.id!r}")


class TransitionClass(enum.Enum):
    """The expert's difficulty classes of a transition (III-A.1)."""

    EASY = "easy"
    COMPLEX = "complex"
    IMPOSSIBLE = "impossible"


#: The success probability the paper gives each class (III-A.1).
PAPER_CLASS_PROBABILITIES: Mapping[TransitionClass, float] = MappingProxyType({
    TransitionClass.EASY: 0.8,
    TransitionClass.COMPLEX: 0.2,
    TransitionClass.IMPOSSIBLE: 0.0,
})

#: Array code of each class in (M, N, N) class tables.
CLASS_CODES: Mapping[TransitionClass, int] = MappingProxyType({
    TransitionClass.IMPOSSIBLE: 0, TransitionClass.COMPLEX: 1, TransitionClass.EASY: 2,
})
CLASS_OF_CODE: Mapping[int, TransitionClass] = MappingProxyType(
    {code: cls for cls, code in CLASS_CODES.items()})


class Movement(enum.Enum):
    """In-hand movements of Elliott and Connolly ([15]) plus the paper's finger gaiting."""

    # Simple synergies.
    PINCH = "pinch"
    DYNAMIC_TRIPOD = "dynamic tripod"
    SQUEEZE = "squeeze"
    # Reciprocal synergies.
    TWIDDLE = "twiddle"
    ROCK = "rock"
    RADIAL_ROLL = "radial roll"
    INDEX_ROLL = "index roll"
    FULL_ROLL = "full roll"
    # Sequential patterns.
    ROTARY_STEP = "rotary step"
    INTERDIGITAL_STEP = "interdigital step"
    LINEAR_STEP = "linear step"
    # Needs finger movement and power together.
    PALMAR_SLIDE = "palmar slide"
    # Added by the paper: a finger stops touching the object and is placed elsewhere.
    FINGER_GAITING = "finger gaiting"


#: The movement that re-forms a grasp without changing any attribute, by opposition.
_ADJUSTMENT = {
    "palm": Movement.SQUEEZE,  # re-wrap to another diameter or shape
    "pad": Movement.PINCH,  # change the fingertips' aperture or contact point
    "side": Movement.INTERDIGITAL_STEP,  # move the object to another place along the fingers
}


def movements_between(source: Grasp, target: Grasp) -> tuple[Movement, ...]:
    """Given two distinct grasps, return the in-hand movements from source to target (III-A.1).

    One movement per attribute that changes, in this order:
    - the palm starts or stops touching the object: palmar slide (it slides between the palm
      and the fingers; the Fixed Hook's object hangs on the fingers, so none for it);
    - side opposition on one side only: radial roll (rolled between the thumb and the radial
      side of the index);
    - thumb abducted <-> adducted: finger gaiting of the thumb;
    - fingers placed on the object: finger gaiting; fingers lifted off it: finger gaiting;
    - precision pad <-> power pad: squeeze (the flexed fingers press or relax);
    - nothing of the above: one adjustment (squeeze in the palm, pinch at the pads,
      interdigital step along the fingers' sides), as between Large and Small Diameter.
    """
    movements: list[Movement] = []
    if source.palm_contact != target.palm_contact:
        movements.append(Movement.PALMAR_SLIDE)
    if (source.opposition == "side") != (target.opposition == "side"):
        movements.append(Movement.RADIAL_ROLL)
    if source.thumb != target.thumb:
        movements.append(Movement.FINGER_GAITING)
    if target.fingers - source.fingers:
        movements.append(Movement.FINGER_GAITING)
    if source.fingers - target.fingers:
        movements.append(Movement.FINGER_GAITING)
    if source.opposition == target.opposition == "pad" and (
            source.is_power_pad != target.is_power_pad):
        movements.append(Movement.SQUEEZE)
    if not movements:
        movements.append(_ADJUSTMENT[target.opposition])
    return tuple(movements)


def _ordered(values: Sequence[str], scale: tuple[str, ...]) -> NDArray[np.bool_]:
    """between[i, j, k]: value k lies in the closed interval of values i and j on `scale`."""
    rank = np.array([scale.index(v) for v in values])
    low = np.minimum(rank[:, None], rank[None, :])
    high = np.maximum(rank[:, None], rank[None, :])
    return (low[:, :, None] <= rank[None, None, :]) & (rank[None, None, :] <= high[:, :, None])


def _either_end(values: Sequence[object]) -> NDArray[np.bool_]:
    """between[i, j, k]: value k equals value i or value j."""
    same = np.array([[a == b for b in values] for a in values])
    return same[:, None, :] | same[None, :, :]


def _attributes(grasp: Grasp) -> tuple[object, ...]:
    """Everything `lies_between` compares."""
    return (grasp.category, grasp.opposition, grasp.aperture, grasp.thumb, grasp.object_shape,
            grasp.palm_contact, grasp.fingers)


def lies_between(grasps: Sequence[Grasp]) -> NDArray[np.bool_]:
    """Given the grasps, return between (N, N, N): between[i, j, k] is True when grasp k lies
    between grasps i and j in every attribute, so that the hand passes through k on its way
    from i to j (the paper's "intermediate grasp (as defined in the grasps list)", III-A.1):
    - category (power < intermediate < precision), opposition (palm < pad < side: the object
      travels from the palm over the finger pads to the fingers' side) and aperture (tiny <
      small < medium < large: the hand opens and closes continuously): k's value lies in the
      closed interval of i's and j's;
    - thumb, object shape and palm contact: k's value is i's or j's;
    - the fingers holding the object: k holds with i's fingers or with j's. Fingers are placed
      or lifted together, in one finger gaiting (`movements_between`), so a grasp with a third
      set of fingers is not on the way;
    - and k differs from both i and j in some attribute (a grasp with an end's attributes is
      that end's hand configuration, not a step between).
    Indices follow `grasps`.
    """
    between = (
        _ordered([g.category for g in grasps], CATEGORIES)
        & _ordered([g.opposition for g in grasps], OPPOSITIONS)
        & _ordered([g.aperture for g in grasps], APERTURES)
        & _either_end([g.thumb for g in grasps])
        & _either_end([g.object_shape for g in grasps])
        & _either_end([g.palm_contact for g in grasps])
        & _either_end([g.fingers for g in grasps])
    )
    same = np.array([[_attributes(a) == _attributes(b) for b in grasps] for a in grasps])
    return between & ~same[:, None, :] & ~same[None, :, :]


def intermediate_grasps(grasps: Sequence[Grasp]) -> dict[tuple[int, int], tuple[int, ...]]:
    """Given the grasps, return for every ordered pair of distinct grasp ids the ids of the
    listed grasps that lie between them (`lies_between`), sorted."""
    between = lies_between(grasps)
    ids = [g.id for g in grasps]
    return {
        (ids[i], ids[j]): tuple(ids[k] for k in np.flatnonzero(between[i, j]))
        for i in range(len(ids)) for j in range(len(ids)) if i != j
    }


@dataclass(frozen=True)
class TransitionRule:
    """The class of one transition g_i -> g_j, the movements it takes, the listed grasps
    between them and the deciding rule."""

    transition_class: TransitionClass
    movements: tuple[Movement, ...]
    rule: str
    intermediates: tuple[int, ...] = ()


Rule = Callable[[Grasp, Grasp, tuple[Movement, ...]], TransitionClass | None]


def contact_break(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: no finger holds the object in both grasps, so every finger lets go at once
    and the palm or thumb alone cannot keep it: hand-object contact is stopped (III-A.1)."""
    if source.fingers & target.fingers:
        return None
    return TransitionClass.IMPOSSIBLE


def unstable_thumb(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the thumb changes posture while it opposes the fingers (no palm in either
    grasp), so for a moment the object rests on the fingers' surface alone, unstable (III-A.1)."""
    if source.thumb == target.thumb or source.palm_contact or target.palm_contact:
        return None
    return TransitionClass.COMPLEX


def palm_to_finger_translation(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the object leaves the palm for the finger pads. This is Exner's palm-to-finger
    translation, harder than its reverse (children master it a year later): the fingers push
    the object out of the palm's hold, and for a moment it lies on the fingers' surface without
    opposition, unstable (III-A.1). Finger-to-palm translation is not complex on that account."""
    if source.palm_contact and target.opposition == "pad":
        return TransitionClass.COMPLEX
    return None


def single_movement(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Easy: the direct transition uses a single in-hand movement (III-A.1)."""
    return TransitionClass.EASY if len(movements) == 1 else None


def several_movements(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the direct transition combines two movements or more, done together
    (III-A.1)."""
    return TransitionClass.COMPLEX


#: The rules in the order they are tried; the first that returns a class decides.
RULES: tuple[Rule, ...] = (
    contact_break,
    unstable_thumb,
    palm_to_finger_translation,
    single_movement,
    several_movements,
)


def classify_transition(source: Grasp, target: Grasp) -> TransitionRule:
    """Given two distinct grasps, return the class of the direct transition source -> target
    by `RULES` (III-A.1)."""
    if source.id == target.id:
        raise ValueError(f"grasp {source.id} -> itself is a hold (eq. 8), not a transition")
    movements = movements_between(source, target)
    for rule in RULES:
        decided = rule(source, target, movements)
        if decided is not None:
            return TransitionRule(decided, movements, rule.__name__)
    raise AssertionError("several_movements decides every transition")


def derive_transition_classes(grasps: Sequence[Grasp]) -> dict[tuple[int, int], TransitionRule]:
    """Given the grasps, return for every ordered pair (i, j), i != j, of grasp ids the class
    of the direct transition by `RULES` and the listed grasps between them (III-A.1)."""
    between = intermediate_grasps(grasps)
    return {
        (source.id, target.id): replace(classify_transition(source, target),
                                        intermediates=between[source.id, target.id])
        for source in grasps
        for target in grasps
        if source.id != target.id
    }


def _probability_of_code(probabilities: Mapping[TransitionClass, float]) -> NDArray[np.float64]:
    """The probability of each class code (CLASS_CODES), checked to lie in [0, 1]."""
    for transition_class in TransitionClass:
        value = probabilities[transition_class]
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"probability of {transition_class.value} is {value}, not in [0, 1]")
    return np.array([probabilities[CLASS_OF_CODE[code]] for code in range(len(CLASS_CODES))])


def feasibility_matrix(objects: Sequence[GraspObject], n_grasps: int) -> NDArray[np.bool_]:
    """Given the objects, return feasible (M, N): feasible[m, i] is False iff grasp i + 1 is
    impossible on object m (III-A.1, second step)."""
    feasible = np.ones((len(objects), n_grasps), dtype=bool)
    for m, grasp_object in enumerate(objects):
        for infeasible in grasp_object.infeasible_grasps:
            if not 1 <= infeasible <= n_grasps:
                raise ValueError(
                    f"object {grasp_object.id!r}: grasp {infeasible} is not in 1..{n_grasps}"
                )
            feasible[m, grasp_index(infeasible)] = False
    return feasible


def part_holds(objects: Sequence[GraspObject], grasp_ids: Sequence[int]) -> NDArray[np.bool_]:
    """Given the objects and the grasp ids in array order, return holds (M, N, P):
    holds[m, i, p] is True when grasp grasp_ids[i] holds part p of object m (P the most parts
    of any object). An object without parts is one piece held by every grasp possible on it."""
    n_parts = max((len(o.parts) for o in objects), default=0)
    holds = np.zeros((len(objects), len(grasp_ids), max(n_parts, 1)), dtype=bool)
    for m, grasp_object in enumerate(objects):
        if not grasp_object.parts:
            holds[m, :, 0] = [g not in grasp_object.infeasible_grasps for g in grasp_ids]
        for p, part in enumerate(grasp_object.parts):
            holds[m, :, p] = [g in part.grasps for g in grasp_ids]
    return holds


#: Where a cell's class comes from besides the rules of `RULES`, highest precedence first. The
#: object's override beats the object rules it can correct; `infeasible_grasp` beats everything,
#: since no class makes possible a grasp the object rules out (III-A.1, second step).
INFEASIBLE_GRASP = "infeasible_grasp"
OBJECT_OVERRIDE = "object_override"
NO_SHARED_PART = "no_shared_part"
OVERRIDE = "override"
INTERMEDIATE_GRASP = "intermediate_grasp"


@dataclass(frozen=True)
class ObjectClasses:
    """The class of every transition for every object (M, N, N), axes object, from, to, as
    CLASS_CODES, and the rule that decided each cell (an index into `rule_names`: a rule of
    `RULES`, an override, or an object rule); the diagonal is meaningless. `general` (N, N) is
    the object-independent table: an object held as one piece by every grasp (III-A.1)."""

    codes: NDArray[np.int8]
    rule: NDArray[np.int16]
    rule_names: tuple[str, ...]
    general: NDArray[np.int8]

    @property
    def overridden(self) -> NDArray[np.bool_]:
        """(M, N, N) bool: the cells an override (all objects or this object) decided."""
        return np.isin(self.rule, [self.rule_names.index(OVERRIDE),
                                   self.rule_names.index(OBJECT_OVERRIDE)])

    def probabilities(self, values: Mapping[TransitionClass, float]) -> NDArray[np.float64]:
        """p (M, N, N) of every cell from the class probabilities, diagonal 0 (eq. 10)."""
        p = _probability_of_code(values)[self.codes]
        p[:, np.arange(p.shape[1]), np.arange(p.shape[1])] = 0.0
        return p


def object_classes(
    *,
    grasp_ids: Sequence[int],
    derived: Mapping[tuple[int, int], TransitionRule],
    objects: Sequence[GraspObject],
    overrides: Mapping[tuple[int, int], TransitionClass],
    object_overrides: Mapping[tuple[str, int, int], TransitionClass],
) -> ObjectClasses:
    """Given the grasp ids in array order, the direct classes of `derive_transition_classes`
    (with their intermediate grasps), the objects, the all-object overrides by (from, to) and
    the per-object ones by (object id, from, to), return every object's classes (III-A.1).

    Object rules:
    - `intermediate_grasp`: impossible when a grasp lying between the two (`lies_between`)
      holds a part of the object that both hold: the hand passes through it, so the direct
      transition "uses an intermediate grasp" (III-A.1). A grasp the object cannot take, or
      that holds another part, is no step the hand passes through with this object;
    - `no_shared_part`: impossible when no part of the object is held by both grasps: the hand
      must let go of one part to take another, contact is stopped (III-A.1);
    - `infeasible_grasp`: impossible when either grasp is impossible on the object.
    Precedence, highest first: infeasible_grasp, the object's override, no_shared_part, the
    all-object override, intermediate_grasp, the direct class.
    """
    n_grasps, n_objects = len(grasp_ids), len(objects)
    index = {g: i for i, g in enumerate(grasp_ids)}
    rule_names = tuple(sorted({rule.rule for rule in derived.values()}))
    names = (*rule_names, INTERMEDIATE_GRASP, OVERRIDE, NO_SHARED_PART, OBJECT_OVERRIDE,
             INFEASIBLE_GRASP)
    code = {name: np.int16(k) for k, name in enumerate(names)}
    direct = np.zeros((n_grasps, n_grasps), dtype=np.int8)
    direct_rule = np.zeros((n_grasps, n_grasps), dtype=np.int16)
    between = np.zeros((n_grasps, n_grasps, n_grasps), dtype=bool)
    for (source, target), rule in derived.items():
        cell = index[source], index[target]
        direct[cell] = CLASS_CODES[rule.transition_class]
        direct_rule[cell] = code[rule.rule]
        between[(*cell, [index[k] for k in rule.intermediates])] = True
    general_override = np.full((n_grasps, n_grasps), -1, dtype=np.int8)
    for (source, target), cls in overrides.items():
        general_override[index[source], index[target]] = CLASS_CODES[cls]
    object_override = np.full((n_objects, n_grasps, n_grasps), -1, dtype=np.int8)
    position = {o.id: m for m, o in enumerate(objects)}
    for (object_id, source, target), cls in object_overrides.items():
        object_override[position[object_id], index[source], index[target]] = CLASS_CODES[cls]
    feasible = np.array([[g not in o.infeasible_grasps for g in grasp_ids] for o in objects],
                        dtype=bool).reshape(n_objects, n_grasps)
    holds = part_holds(objects, grasp_ids)
    impossible = np.int8(CLASS_CODES[TransitionClass.IMPOSSIBLE])
    every_grasp = np.ones((1, n_grasps, 1), dtype=bool)
    general = _decide(direct, direct_rule, [
        (_passes_through(between, every_grasp)[0], impossible, code[INTERMEDIATE_GRASP]),
        (general_override >= 0, general_override, code[OVERRIDE]),
    ])[0]
    shape = (n_objects, n_grasps, n_grasps)
    codes, rules = _decide(np.broadcast_to(direct, shape), np.broadcast_to(direct_rule, shape), [
        (_passes_through(between, holds), impossible, code[INTERMEDIATE_GRASP]),
        (np.broadcast_to(general_override >= 0, shape), np.broadcast_to(general_override, shape),
         code[OVERRIDE]),
        (~np.einsum("mip,mjp->mij", holds, holds), impossible, code[NO_SHARED_PART]),
        (object_override >= 0, object_override, code[OBJECT_OVERRIDE]),
        (~(feasible[:, :, None] & feasible[:, None, :]), impossible, code[INFEASIBLE_GRASP]),
    ])
    return ObjectClasses(codes=codes, rule=rules, rule_names=names, general=general)


def _passes_through(between: NDArray[np.bool_], holds: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(M, N, N): some grasp k between i and j holds a part of object m that i and j hold."""
    passes = np.zeros((holds.shape[0], *between.shape[:2]), dtype=bool)
    for p in range(holds.shape[2]):
        part = holds[:, :, p]  # (M, N)
        on_part = np.einsum("ijk,mk->mij", between, part) > 0
        passes |= on_part & part[:, :, None] & part[:, None, :]
    return passes


def _decide(
    codes: NDArray[np.int8], rules: NDArray[np.int16],
    layers: Sequence[tuple[NDArray[np.bool_], NDArray[np.int8] | np.int8, np.int16]],
) -> tuple[NDArray[np.int8], NDArray[np.int16]]:
    """Apply (where, class code, rule) layers in rising precedence: each decides its cells."""
    codes, rules = codes.copy(), rules.copy()
    for where, cls, rule in layers:
        codes = np.where(where, cls, codes).astype(np.int8)
        rules[where] = rule
    return codes, rules
