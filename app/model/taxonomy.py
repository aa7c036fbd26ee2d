"""The Feix grasp taxonomy, the paper's objects and the expert transition classes (II, III-A.1).

The canonical grasps g_1..g_N (eq. 1, N = 33) are the Feix taxonomy; the objects o_1..o_M
(eq. 3) are prototypes whose influence is binary: a grasp is possible on them or not (III-A.1,
second step). An expert sorts every transition g_i -> g_j into three classes (III-A.1):
impossible (p_ij = 0: "any tentative of transition uses an intermediate grasp (as defined in
the grasps list), or the object and hand contact is stopped"), easy (a single action,
p_ij = 0.8) or complex (two actions or more, or an unstable moment, p_ij = 0.2).

This module is the vocabulary: the grasps' and objects' attributes, the classes and the in-hand
movements, and the arrays made of them. The rules that sort transitions into the classes are in
`transition_rules`.

Grasp ids are 1-based as in the taxonomy; arrays use index = id - 1 (`grasp_index`).
"""

from __future__ import annotations

import enum
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

#: Feix's types, ordered: intermediate grasps share power and precision elements equally.
CATEGORIES = ("power", "intermediate", "precision")
#: Feix's opposition types, ordered: between palm and side the object passes the finger pads.
OPPOSITIONS = ("palm", "pad", "side")
THUMB_POSITIONS = ("abducted", "adducted")
#: How the fingers hold the object: curled round it (wraps, hooks, the power pad spheres), on
#: their pads, at their tips (24 Tip Pinch), extended flat under it, or by their sides (side
#: opposition).
FINGER_POSTURES = ("curled", "pads", "tips", "extended", "side")
#: The object shape a grasp is made for (Cutkosky's object-geometry branches, grasps.csv).
GRASP_SHAPES = ("cylinder", "disk", "sphere", "flat", "loop")
#: A grasp's aperture: the range of the part's extent, in mm, the hand closes on ("8-35").
_APERTURE = re.compile(r"^(\d+(?:\.\d+)?)-(\d+(?:\.\d+)?)$")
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


def aperture_range(aperture: str) -> tuple[float, float]:
    """Given an aperture such as "8-35", return (8.0, 35.0): the extents in mm it holds."""
    match = _APERTURE.match(aperture)
    if match is None:
        raise ValueError(f"aperture {aperture!r} is not a range of mm like '8-35'")
    low, high = float(match.group(1)), float(match.group(2))
    if not 0 < low < high:
        raise ValueError(f"aperture {aperture!r} must rise from a positive width")
    return low, high


def _check_choice(field: str, value: str, allowed: tuple[str, ...]) -> None:
    """Raise ValueError unless value is one of allowed."""
    if value not in allowed:
        raise ValueError(f"{field} {value!r} is not one of {', '.join(allowed)}")


@dataclass(frozen=True)
class Grasp:
    """A canonical grasp g_i of the Feix taxonomy (eq. 1), with its shape, opening and contacts.

    The object shape and hand opening it is made for and whether the palm and the thumb touch the
    object (grasps.csv).
    """

    id: int
    name: str
    category: str
    opposition: str
    thumb: str
    virtual_fingers: str
    object_shape: str
    aperture: str
    palm_contact: bool
    finger_posture: str
    thumb_contact: bool = True

    def __post_init__(self) -> None:
        """Reject attribute values outside the taxonomy's vocabulary."""
        if self.id < 1:
            raise ValueError(f"grasp id {self.id} must be >= 1")
        _check_choice("category", self.category, CATEGORIES)
        _check_choice("opposition", self.opposition, OPPOSITIONS)
        _check_choice("thumb", self.thumb, THUMB_POSITIONS)
        _check_choice("object_shape", self.object_shape, GRASP_SHAPES)
        aperture_range(self.aperture)
        vf2_digits(self.virtual_fingers)
        if self.palm_contact and self.opposition != "palm":
            raise ValueError(f"palm_contact needs palm opposition, not {self.opposition}")
        _check_choice("finger_posture", self.finger_posture, FINGER_POSTURES)
        if (self.finger_posture == "side") != (self.opposition == "side"):
            raise ValueError("finger_posture is side exactly in side opposition, not "
                             f"{self.finger_posture} in {self.opposition} opposition")
        if self.palm_contact and self.finger_posture == "pads":
            raise ValueError("with the palm on the object the fingers are curled or extended")

    @property
    def fingers(self) -> frozenset[int]:
        """Fingers holding the object (2 = index .. 5 = little): VF2, and a side-opposing index.

        The index touches in side opposition always: its side is VF2, or its pad joins VF1.
        """
        digits = vf2_digits(self.virtual_fingers)
        return digits | {_INDEX} if self.opposition == "side" else digits

    @property
    def aperture_mm(self) -> tuple[float, float]:
        """The extents in mm (low, high) of a part this grasp can close on."""
        return aperture_range(self.aperture)

    @property
    def thumb_state(self) -> str:
        """The thumb's posture on the object.

        Abducted, adducted, or "off" when it does not touch it (15 Fixed Hook, 23 Adduction
        Grip).
        """
        return self.thumb if self.thumb_contact else "off"


@dataclass(frozen=True)
class ObjectPart:
    """A part of an object (a bottle's neck, a mug's rim): its grasps, neighbours and extents.

    The grasp ids that hold it, the parts the hand reaches from it by sliding along the object, and
    the extents in mm a hand closes on (seed_data/objects.toml).
    """

    name: str
    grasps: frozenset[int]
    adjacent: frozenset[str] = frozenset()
    grasped_mm: tuple[float, ...] = ()


@dataclass(frozen=True)
class GraspObject:
    """A prototype object o_m (eq. 3) with the grasps impossible on it (III-A.1) and its parts.

    An object without parts is held as one piece.
    """

    id: str
    name: str
    shape: str
    size: str
    infeasible_grasps: frozenset[int]
    rationale: str
    parts: tuple[ObjectPart, ...] = ()

    def __post_init__(self) -> None:
        """Reject objects whose shapes, sizes, part grasps or adjacency are not allowed.

        Shapes and sizes outside the classes of [13], parts held by a grasp impossible on the
        object, a grasp holding two parts and adjacency to unknown parts.
        """
        _check_choice("shape", self.shape, SHAPES)
        _check_choice("size", self.size, SIZES)
        names = {part.name for part in self.parts}
        for k, part in enumerate(self.parts):
            clash = part.grasps & self.infeasible_grasps
            if clash:
                raise ValueError(f"part {part.name!r} is held by grasps {sorted(clash)}, "
                                 f"which are impossible on {self.id!r}")
            for other in self.parts[k + 1:]:
                shared = part.grasps & other.grasps
                if shared:
                    raise ValueError(f"grasps {sorted(shared)} hold both {part.name!r} and "
                                     f"{other.name!r} of {self.id!r}: a grasp holds one part")
            unknown = part.adjacent - names - {part.name}
            if unknown or part.name in part.adjacent:
                raise ValueError(f"part {part.name!r} of {self.id!r} is adjacent to "
                                 f"{sorted(unknown | (part.adjacent & {part.name}))}, "
                                 f"not another of its parts {sorted(names)}")

    def part_of(self, grasp_id: int) -> ObjectPart | None:
        """The part the grasp holds on this object, None if the grasp is impossible on it."""
        return next((part for part in self.parts if grasp_id in part.grasps), None)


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


def probability_of_code(probabilities: Mapping[TransitionClass, float]) -> NDArray[np.float64]:
    """(3,) the probability of each class code (index: CLASS_CODES), checked to lie in [0, 1]."""
    for transition_class in TransitionClass:
        value = probabilities[transition_class]
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"probability of {transition_class.value} is {value}, not in [0, 1]")
    return np.array([probabilities[CLASS_OF_CODE[code]] for code in range(len(CLASS_CODES))])


def feasibility_matrix(objects: Sequence[GraspObject], n_grasps: int) -> NDArray[np.bool_]:
    """feasible (M, N): feasible[m, i] is False iff grasp i + 1 is impossible on object m (III-A.1).

    The second step of III-A.1, from the objects.
    """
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
    """holds (M, N, P): holds[m, i, p] is True when grasp grasp_ids[i] holds part p of object m.

    Given the objects and the grasp ids in array order; P is the most parts of any object. An object
    without parts is one piece held by every grasp possible on it.
    """
    n_parts = max((len(o.parts) for o in objects), default=0)
    holds = np.zeros((len(objects), len(grasp_ids), max(n_parts, 1)), dtype=bool)
    for m, grasp_object in enumerate(objects):
        if not grasp_object.parts:
            holds[m, :, 0] = [g not in grasp_object.infeasible_grasps for g in grasp_ids]
        for p, part in enumerate(grasp_object.parts):
            holds[m, :, p] = [g in part.grasps for g in grasp_ids]
    return holds


def part_adjacency(objects: Sequence[GraspObject]) -> NDArray[np.bool_]:
    """adjacent (M, P, P): whether the hand slides from part p of object m to part q, holding on.

    adjacent[m, p, q] is True when the hand slides from part p to part q without letting go
    (symmetric; P as in `part_holds`).
    """
    n_parts = max(max((len(o.parts) for o in objects), default=0), 1)
    adjacent = np.zeros((len(objects), n_parts, n_parts), dtype=bool)
    for m, grasp_object in enumerate(objects):
        position = {part.name: p for p, part in enumerate(grasp_object.parts)}
        for p, part in enumerate(grasp_object.parts):
            for name in part.adjacent:
                adjacent[m, p, position[name]] = adjacent[m, position[name], p] = True
    return adjacent
