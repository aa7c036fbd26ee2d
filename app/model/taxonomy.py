"""The Feix grasp taxonomy, the paper's objects and the expert transition classes (II, III-A.1).

The canonical grasps g_1..g_N (eq. 1, N = 33) are the Feix taxonomy; the objects o_1..o_M
(eq. 3) are prototypes whose only influence is binary: a grasp is possible on them or not
(III-A.1, second step). An expert sorts every transition g_i -> g_j into three classes
(III-A.1): impossible (p_ij = 0), easy (one in-hand movement, p_ij = 0.8) or complex (two
movements or more, or an unstable moment, p_ij = 0.2). Here the expert's judgement is written
as explicit rules on the grasps' attributes, so that a reviewer can check each of them:

1. `movements_between` lists the in-hand movements of Elliott and Connolly (the paper's [15])
   plus finger gaiting that a transition takes, one per attribute that changes.
2. `RULES` turns those movements into a class; the first rule that decides wins.

Grasp ids are 1-based as in the taxonomy; arrays use index = id - 1 (`grasp_index`).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

CATEGORIES = ("power", "intermediate", "precision")
OPPOSITIONS = ("palm", "pad", "side")
THUMB_POSITIONS = ("abducted", "adducted")
#: Object shapes and sizes of the paper's reference [13] (II).
SHAPES = ("flat", "rounded")
SIZES = ("small", "long", "large")

#: VF2 digits, optionally followed by the VF3 digits in parentheses (double: sometimes used).
_VIRTUAL_FINGERS = re.compile(r"^([1-5])(?:-([1-5]))?(?: \(\(?[1-5](?:-[1-5])?\)?\))?$")
_INDEX = 2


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
    """A canonical grasp g_i of the Feix taxonomy (eq. 1)."""

    id: int
    name: str
    category: str
    opposition: str
    thumb: str
    virtual_fingers: str

    def __post_init__(self) -> None:
        """Reject attribute values outside the taxonomy's vocabulary."""
        if self.id < 1:
            raise ValueError(f"grasp id {self.id} must be >= 1")
        _check_choice("category", self.category, CATEGORIES)
        _check_choice("opposition", self.opposition, OPPOSITIONS)
        _check_choice("thumb", self.thumb, THUMB_POSITIONS)
        vf2_digits(self.virtual_fingers)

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
class GraspObject:
    """A prototype object o_m (eq. 3) with the grasps impossible on it (III-A.1)."""

    id: str
    name: str
    shape: str
    size: str
    infeasible_grasps: frozenset[int]
    rationale: str

    def __post_init__(self) -> None:
        """Reject shapes and sizes outside the classes of [13]."""
        _check_choice("shape", self.shape, SHAPES)
        _check_choice("size", self.size, SIZES)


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
    - opposition palm <-> pad: palmar slide (the object slides between palm and finger pads);
      pad <-> side: radial roll (rolled between thumb and the radial side of the index);
      palm <-> side: both, the object passing through the pads on the way;
    - thumb abducted <-> adducted: finger gaiting of the thumb;
    - fingers placed on the object: finger gaiting; fingers lifted off it: finger gaiting;
    - into or out of a power pad grasp: squeeze (the flexed fingers press or relax);
    - nothing of the above: one adjustment (squeeze in the palm, pinch at the pads,
      interdigital step along the fingers' sides), as between Large and Small Diameter.
    """
    movements: list[Movement] = []
    oppositions = {source.opposition, target.opposition}
    if "palm" in oppositions and len(oppositions) == 2:
        movements.append(Movement.PALMAR_SLIDE)
    if "side" in oppositions and len(oppositions) == 2:
        movements.append(Movement.RADIAL_ROLL)
    if source.thumb != target.thumb:
        movements.append(Movement.FINGER_GAITING)
    if target.fingers - source.fingers:
        movements.append(Movement.FINGER_GAITING)
    if source.fingers - target.fingers:
        movements.append(Movement.FINGER_GAITING)
    if source.is_power_pad != target.is_power_pad:
        movements.append(Movement.SQUEEZE)
    if not movements:
        movements.append(_ADJUSTMENT[target.opposition])
    return tuple(movements)


@dataclass(frozen=True)
class TransitionRule:
    """The class of one transition g_i -> g_j, the movements it takes and the deciding rule."""

    transition_class: TransitionClass
    movements: tuple[Movement, ...]
    rule: str


Rule = Callable[[Grasp, Grasp, tuple[Movement, ...]], TransitionClass | None]


def contact_break(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: no finger holds the object in both grasps, so every finger lets go at once
    and the palm or thumb alone cannot keep it: hand-object contact is stopped (III-A.1)."""
    if source.fingers & target.fingers:
        return None
    return TransitionClass.IMPOSSIBLE


def opposition_jump(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: between palm and side opposition the object must be held at the finger pads,
    where the slide ends and the roll starts; that is a pad grasp of the list (III-A.1)."""
    if {source.opposition, target.opposition} != {"palm", "side"}:
        return None
    return TransitionClass.IMPOSSIBLE


def power_pad_regrasp(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: in a power pad grasp the flexed fingers press the object, which can then
    neither slide nor roll; changing opposition first relaxes it (squeeze) into the precision
    pad grasp with the same fingers, an intermediate grasp of the list (III-A.1)."""
    if source.opposition == target.opposition or not (source.is_power_pad or target.is_power_pad):
        return None
    return TransitionClass.IMPOSSIBLE


def too_many_movements(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: three movements or more are not done at once; the hand rests in a grasp of
    the list after some of them, so the transition uses an intermediate grasp (III-A.1)."""
    if len(movements) < 3:
        return None
    return TransitionClass.IMPOSSIBLE


def unstable_thumb(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the thumb changes posture while it opposes the fingers (no palm in either
    grasp), so for a moment the object rests on the fingers' surface alone, unstable (III-A.1)."""
    if source.thumb == target.thumb or "palm" in (source.opposition, target.opposition):
        return None
    return TransitionClass.COMPLEX


def single_movement(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Easy: the direct transition uses a single in-hand movement (III-A.1)."""
    return TransitionClass.EASY if len(movements) == 1 else None


def several_movements(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the direct transition combines two movements, done together (III-A.1)."""
    return TransitionClass.COMPLEX


#: The rules in the order they are tried; the first that returns a class decides.
RULES: tuple[Rule, ...] = (
    contact_break,
    opposition_jump,
    power_pad_regrasp,
    too_many_movements,
    unstable_thumb,
    single_movement,
    several_movements,
)


def classify_transition(source: Grasp, target: Grasp) -> TransitionRule:
    """Given two distinct grasps, return the class of source -> target by `RULES` (III-A.1)."""
    if source.id == target.id:
        raise ValueError(f"grasp {source.id} -> itself is a hold (eq. 8), not a transition")
    movements = movements_between(source, target)
    for rule in RULES:
        decided = rule(source, target, movements)
        if decided is not None:
            return TransitionRule(decided, movements, rule.__name__)
    raise AssertionError("several_movements decides every transition")


def derive_transition_classes(grasps: Sequence[Grasp]) -> dict[tuple[int, int], TransitionRule]:
    """Given the grasps, return the rule-derived class of every ordered pair (i, j), i != j, of
    grasp ids (III-A.1)."""
    return {
        (source.id, target.id): classify_transition(source, target)
        for source in grasps
        for target in grasps
        if source.id != target.id
    }


def class_probability_matrix(
    classes: Mapping[tuple[int, int], TransitionClass],
    probabilities: Mapping[TransitionClass, float],
    n_grasps: int,
) -> NDArray[np.float64]:
    """Given the class of every ordered pair of grasp ids, return p (N, N), p[i, j] the success
    probability of g_{i+1} -> g_{j+1} given by its class, diagonal 0 (III-A.1, eq. 10)."""
    for transition_class in TransitionClass:
        value = probabilities[transition_class]
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"probability of {transition_class.value} is {value}, not in [0, 1]")
    p = np.zeros((n_grasps, n_grasps))
    for source in range(1, n_grasps + 1):
        for target in range(1, n_grasps + 1):
            if source == target:
                continue
            if (source, target) not in classes:
                raise ValueError(f"transition {source} -> {target} has no class")
            p[grasp_index(source), grasp_index(target)] = probabilities[classes[source, target]]
    return p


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
