"""The expert's transition classes as explicit rules on the grasps' attributes (III-A.1).

The canonical grasps g_1..g_N (eq. 1, N = 33) are the Feix taxonomy; the objects o_1..o_M
(eq. 3) are prototypes whose influence is binary: a grasp is possible on them or not (III-A.1,
second step). An expert sorts every transition g_i -> g_j into three classes (III-A.1):
impossible (p_ij = 0: "any tentative of transition uses an intermediate grasp (as defined in
the grasps list), or the object and hand contact is stopped"), easy (a single action,
p_ij = 0.8) or complex (two actions or more, or an unstable moment, p_ij = 0.2). Here that
judgement is written as explicit rules on the grasps' attributes, so that a reviewer can check
each of them:

1. `hand_changes` lists what changes between two grasps (the palm, the side opposition, the
   thumb, the fingers placed, the fingers lifted, the fingers' flexion), each one in-hand
   movement of Elliott and Connolly (the paper's [15]) or a finger gaiting.
2. `RULES` turns them into the class of the direct transition; the first rule that decides
   wins (`derive_transition_classes`).
3. `on_the_way` finds the listed grasps the hand passes through: those reached by some of the
   movements of a transition of two movements or more, the rest leading on to its end.
4. `object_classes` gives the object-independent class (the easiest over the objects) and every
   object's classes: the object-independent class where both grasps hold the same part, a slide
   between adjacent parts, impossible where a grasp is impossible on the object or the hand must
   let go; the expert's overrides on top.

The vocabulary the rules speak (grasps, objects, classes, movements) is `taxonomy`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

#: Feix's types, ordered: intermediate grasps share power and precision elements equally.
from app.model.taxonomy import (
    CLASS_CODES,
    Grasp,
    GraspObject,
    Movement,
    TransitionClass,
    part_adjacency,
    part_holds,
    probability_of_code,
)

#: Fingers by their digit number (2 = index .. 5 = little), for `HandChange.description`.
_FINGER_NAMES = {2: "index", 3: "middle", 4: "ring", 5: "little"}
#: The verb of fingers placed or lifted, for one finger and for several.
_GAITING_VERBS = {"place": ("is placed", "are placed"), "lift": ("lifts", "lift")}
#: What the thumb does to take a position.
_THUMB_WORDS = {"abducted": "is repositioned to oppose (abducted)",
                "adducted": "is repositioned alongside (adducted)"}
#: What the fingers do when they take a posture (grasps.csv's finger_posture).
_POSTURE_WORDS = {"curled": "the fingers curl round it", "pads": "the fingers go onto their pads",
                  "tips": "the fingers go onto their tips", "extended": "the fingers extend flat",
                  "side": "the fingers close against its side"}

#: The movement that re-forms a grasp when nothing else changes, by opposition.
_ADJUSTMENT = {
    "palm": Movement.SQUEEZE,  # re-wrap to another diameter or shape
    "pad": Movement.PINCH,  # change the fingertips' aperture or contact point
    "side": Movement.INTERDIGITAL_STEP,  # move the object to another place along the fingers
}


class HandChange(NamedTuple):
    """One thing that changes from one grasp to another, and the in-hand movement doing it.

    attribute : palm | side | thumb | place | lift | posture | adjust; before, after : its
    values (the fingers placed or lifted for place and lift). Two transitions share a change
    when these are equal, so that a transition can be split into the changes of two others.
    """

    attribute: str
    before: object
    after: object
    movement: Movement

    @property
    def description(self) -> str:
        """What the hand does, in words ("the ring and little fingers lift")."""
        if self.attribute == "palm":
            return "the palm takes the object" if self.after else "the palm lets go"
        if self.attribute == "side":
            return ("rolled onto the side of the index" if self.after
                    else "rolled off the side of the index")
        if self.attribute == "thumb":
            if self.before == "off":
                return f"the thumb is placed ({self.after})"
            if self.after == "off":
                return "the thumb lets go"
            return f"the thumb {_THUMB_WORDS[str(self.after)]}"
        if self.attribute in ("place", "lift"):
            fingers = self.after if self.attribute == "place" else self.before
            named = [_FINGER_NAMES[f] for f in sorted(fingers)]
            one = len(named) == 1
            which = named[0] if one else f"{', '.join(named[:-1])} and {named[-1]}"
            verb = _GAITING_VERBS[self.attribute][0 if one else 1]
            return f"the {which} finger{'' if one else 's'} {verb}"
        if self.attribute == "posture":
            if self.movement is Movement.PINCH:
                return ("the contact moves to the fingertips" if self.after == "tips"
                        else "the contact moves off the fingertips")
            return _POSTURE_WORDS[str(self.after)]
        return "the grip adjusts to another size or shape"


def hand_changes(source: Grasp, target: Grasp) -> tuple[HandChange, ...]:
    """What changes from one grasp to another, one in-hand movement each (III-A.1).

    Given two distinct grasps, return the changes from source to target in this order:
    - palm: the palm starts or stops touching the object: palmar slide (the object slides
      between the palm and the fingers; the Fixed Hook's object hangs on the fingers, so none
      for it);
    - side: side opposition on one side only: radial roll (rolled between the thumb and the
      radial side of the index);
    - thumb: placed on the object, lifted off it, or repositioned between abducted and
      adducted: finger gaiting of the thumb; a thumb on the object in both grasps goes with the
      slide or the roll, which it drives, so that is no movement of its own;
    - place, lift: fingers placed on the object, fingers lifted off it: one finger gaiting
      each, several fingers together counting once;
    - posture: the fingers curl round the object, hold it on their pads or tips or extend flat
      under it (grasps.csv's finger_posture) besides what the palmar slide and the roll do: a
      pinch between the tips and the pads or side, otherwise a squeeze (the fingers flex or
      extend together);
    - adjust, when nothing above changes: one adjustment (squeeze in the palm, pinch at the
      pads, interdigital step along the fingers' sides), as between Large and Small Diameter.
    """
    changes: list[HandChange] = []
    if source.palm_contact != target.palm_contact:
        changes.append(HandChange("palm", source.palm_contact, target.palm_contact,
                                  Movement.PALMAR_SLIDE))
    source_side, target_side = source.opposition == "side", target.opposition == "side"
    if source_side != target_side:
        changes.append(HandChange("side", source_side, target_side, Movement.RADIAL_ROLL))
    # The thumb, on the object in both grasps, goes with it when it rolls between the thumb and
    # the index or slides between the palm and the fingers: the thumb moves the object there.
    carried = (source_side != target_side or source.palm_contact != target.palm_contact) and (
        source.thumb_contact and target.thumb_contact)
    if source.thumb_state != target.thumb_state and not carried:
        changes.append(HandChange("thumb", source.thumb_state, target.thumb_state,
                                  Movement.FINGER_GAITING))
    placed, lifted = target.fingers - source.fingers, source.fingers - target.fingers
    if placed:
        changes.append(HandChange("place", None, placed, Movement.FINGER_GAITING))
    if lifted:
        changes.append(HandChange("lift", lifted, None, Movement.FINGER_GAITING))
    posture = _posture_movement(source, target)
    if posture is not None:
        changes.append(HandChange("posture", source.finger_posture, target.finger_posture,
                                  posture))
    if not changes:
        changes.append(HandChange("adjust", None, None, _ADJUSTMENT[target.opposition]))
    return tuple(changes)


def _posture_movement(source: Grasp, target: Grasp) -> Movement | None:
    """The movement that changes the fingers' posture beyond the palmar slide and the roll, if any.

    The roll moves the object between the index's side and its pad, and the palmar slide carries it
    between the curled fingers and their pads or tips; moving the contact between the tips and the
    pads or the side is a pinch, curling or extending the fingers a squeeze.
    """
    postures = {source.finger_posture, target.finger_posture}
    if len(postures) == 1 or postures == {"side", "pads"}:
        return None
    if "tips" in postures and postures & {"pads", "side"}:
        return Movement.PINCH
    if source.palm_contact != target.palm_contact and postures <= {"curled", "pads", "tips"}:
        return None
    return Movement.SQUEEZE


def movements_between(source: Grasp, target: Grasp) -> tuple[Movement, ...]:
    """The in-hand movements from one grasp to another, one per `hand_changes` (III-A.1)."""
    return tuple(change.movement for change in hand_changes(source, target))


def waypoints(
    source: Grasp, target: Grasp, grasps: Sequence[Grasp]
) -> dict[int, frozenset[HandChange]]:
    """The listed grasps the hand may pass through on a transition, with the changes leading there.

    Some of the changes of source -> target lead from source to the grasp and the others from it to
    target, nothing else changing (no adjustment added). A transition of one movement has none: 9
    Palmar Pinch -> 14 Tripod places the middle finger, whatever grasp shares attributes with both;
    and fingers placed or lifted together are one movement, so 13 Precision Sphere -> 9 Palmar Pinch
    does not pass through a grasp holding with some of those fingers.
    """
    whole = frozenset(hand_changes(source, target))
    if len(whole) < 2:
        return {}
    found: dict[int, frozenset[HandChange]] = {}
    for grasp in grasps:
        if grasp.id in (source.id, target.id):
            continue
        first = frozenset(hand_changes(source, grasp))
        rest = frozenset(hand_changes(grasp, target))
        if any(c.attribute == "adjust" for c in first | rest):
            continue
        if not first & rest and first | rest == whole:
            found[grasp.id] = first
    return found


def every_order_passes(whole: frozenset[HandChange], stops: set[frozenset[HandChange]]) -> bool:
    """Whether every order of a transition's changes stops at a listed grasp on the way.

    Given the changes and the sets of them that lead to a listed grasp: the paper's "any tentative
    of transition uses an intermediate grasp" (III-A.1).
    """

    def avoidable(done: frozenset[HandChange]) -> bool:
        if done == whole:
            return True
        if done and done in stops:
            return False
        return any(avoidable(done | {change}) for change in whole - done)

    return not avoidable(frozenset())


@dataclass(frozen=True)
class TransitionRule:
    """The class of one transition g_i -> g_j, with its movements, stops and deciding rule.

    The movements it takes and what each does, the listed grasps the hand must pass through
    (`intermediate_grasp`) and the rule that decided the class.
    """

    transition_class: TransitionClass
    movements: tuple[Movement, ...]
    rule: str
    intermediates: tuple[int, ...] = ()
    changes: tuple[str, ...] = ()


Rule = Callable[[Grasp, Grasp, tuple[Movement, ...]], TransitionClass | None]

#: The rule of a transition the hand cannot make without passing through listed grasps.
INTERMEDIATE_GRASP = "intermediate_grasp"
#: The fewest movements of a transition the hand must make one after another: two it combines
#: in one motion (the paper's complex "combination of two actions"); of three or more, where
#: every order stops at a listed grasp, it passes through that grasp.
STAGED_MOVEMENTS = 3


def contact_break(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Impossible: nothing holds the object in both grasps, so everything lets go at once.

    No finger, not the thumb, not the palm: hand-object contact is stopped (III-A.1).
    """
    if (source.fingers & target.fingers or source.thumb_contact and target.thumb_contact
            or source.palm_contact and target.palm_contact):
        return None
    return TransitionClass.IMPOSSIBLE


def unstable_thumb(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the thumb swaps abduction and adduction while it opposes the fingers (III-A.1).

    It touches the object in both grasps, the palm in neither, so for a moment the object rests on
    the fingers' surface alone, unstable. Placing a thumb that did not touch the object (from 23
    Adduction Grip) only adds a hold.
    """
    if (source.thumb == target.thumb or not (source.thumb_contact and target.thumb_contact)
            or source.palm_contact or target.palm_contact
            or (source.opposition == "side") != (target.opposition == "side")):
        return None
    return TransitionClass.COMPLEX


def thumb_lets_go(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the thumb lets go of the object and no palm holds it.

    To 23 Adduction Grip, 15 Fixed Hook. for a moment only the fingers' sides or hooks hold it,
    unstable (III-A.1). Placing the thumb (from 23 or 15) only adds a hold, and is not complex
    on that account.
    """
    if source.thumb_contact and not target.thumb_contact and not target.palm_contact:
        return TransitionClass.COMPLEX
    return None


def palm_to_finger_translation(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: a cylinder leaves the palm for the finger pads (III-A.1).

    As in 2 Small Diameter -> 6 Prismatic 4 Finger. This is Exner's palm-to-finger translation,
    harder than its reverse (children master it a year later): the fingers push the object out
    across their surface, and for a moment it lies there without opposition, unstable. A sphere or
    disk stays enclosed by the fingers round it (11 Power Sphere -> 13 Precision Sphere); finger-to-
    palm translation is not complex on that account.
    """
    if (source.palm_contact and target.finger_posture == "pads"
            and source.object_shape == "cylinder"):
        return TransitionClass.COMPLEX
    return None


def flat_on_palm(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: a flat object comes onto the flat palm or leaves it (30 Palmar).

    For a moment it lies on that one plane surface of the hand, unstable (III-A.1's complex
    clause). A rounded object rolling between the cupped palm and the fingers stays held by
    them.
    """
    if source.palm_contact == target.palm_contact:
        return None
    in_palm = source if source.palm_contact else target
    return TransitionClass.COMPLEX if in_palm.object_shape == "flat" else None


def single_movement(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Easy: the direct transition uses a single in-hand movement (III-A.1)."""
    return TransitionClass.EASY if len(movements) == 1 else None


def several_movements(
    source: Grasp, target: Grasp, movements: tuple[Movement, ...]
) -> TransitionClass | None:
    """Complex: the direct transition combines two movements or more, done together (III-A.1)."""
    return TransitionClass.COMPLEX


#: The rules in the order they are tried; the first that returns a class decides.
RULES: tuple[Rule, ...] = (
    contact_break,
    unstable_thumb,
    thumb_lets_go,
    flat_on_palm,
    palm_to_finger_translation,
    single_movement,
    several_movements,
)


def classify_transition(source: Grasp, target: Grasp) -> TransitionRule:
    """The class of the direct transition source -> target by `RULES` (III-A.1).

    Source and target are two distinct grasps.
    """
    if source.id == target.id:
        raise ValueError(f"grasp {source.id} -> itself is a hold (eq. 8), not a transition")
    changes = hand_changes(source, target)
    movements = tuple(change.movement for change in changes)
    for rule in RULES:
        decided = rule(source, target, movements)
        if decided is not None:
            return TransitionRule(decided, movements, rule.__name__,
                                  changes=tuple(c.description for c in changes))
    raise AssertionError("several_movements decides every transition")


def derive_transition_classes(
    grasps: Sequence[Grasp], objects: Sequence[GraspObject]
) -> dict[tuple[int, int], TransitionRule]:
    """The object-independent class of every direct transition (i, j), i != j (III-A.1).

    By `RULES`, unless the hand passes through listed grasps in every order of its movements
    (`intermediate_grasp`, impossible; the grasps named). A grasp counts as a stop only if every
    object part holding both grasps holds it too: the class is the easiest over the objects
    (III-A.1), and on an object without that grasp the direct move exists (for a pair no part holds
    together, every listed grasp counts).
    """
    held = [part.grasps for o in objects for part in o.parts]
    derived: dict[tuple[int, int], TransitionRule] = {}
    for source in grasps:
        for target in grasps:
            if source.id == target.id:
                continue
            rule = classify_transition(source, target)
            if (rule.transition_class is not TransitionClass.IMPOSSIBLE
                    and len(rule.movements) >= STAGED_MOVEMENTS):
                holding = [part for part in held if {source.id, target.id} <= part]
                stops = {k: changes for k, changes in waypoints(source, target, grasps).items()
                         if all(k in part for part in holding)}
                whole = frozenset(hand_changes(source, target))
                if stops and every_order_passes(whole, set(stops.values())):
                    rule = replace(rule, transition_class=TransitionClass.IMPOSSIBLE,
                                   rule=INTERMEDIATE_GRASP, intermediates=tuple(sorted(stops)))
            derived[source.id, target.id] = rule
    return derived


#: Where a cell's class comes from besides the rules of `RULES`, highest precedence first. The
#: object's override beats the part rules it can correct; `infeasible_grasp` beats everything,
#: since no class makes possible a grasp the object rules out (III-A.1, second step).
INFEASIBLE_GRASP = "infeasible_grasp"
OBJECT_OVERRIDE = "object_override"
PARTS_APART = "parts_apart"
PART_SLIDE = "part_slide"
SLIDE_AND_REGRASP = "slide_and_regrasp"
OVERRIDE = "override"


@dataclass(frozen=True)
class ObjectClasses:
    """The class of every transition for every object, and the rule that decided each (III-A.1).

    `classes` (M, N, N), axes object, from, to, as CLASS_CODES, and the deciding rule of each cell
    (an index into `rule_names`: a rule of `RULES`, an override, or an object rule); the diagonal is
    meaningless. `general` (N, N) is the object-independent table, the easiest over the objects, and
    `general_rule` its deciding rules.
    """

    codes: NDArray[np.int8]
    rule: NDArray[np.int16]
    rule_names: tuple[str, ...]
    general: NDArray[np.int8]
    general_rule: NDArray[np.int16]

    @property
    def overridden(self) -> NDArray[np.bool_]:
        """(M, N, N) bool: the cells an override (all objects or this object) decided."""
        return np.isin(self.rule, [self.rule_names.index(OVERRIDE),
                                   self.rule_names.index(OBJECT_OVERRIDE)])

    def probabilities(self, values: Mapping[TransitionClass, float]) -> NDArray[np.float64]:
        """p (M, N, N) of every cell from the class probabilities, diagonal 0 (eq. 10)."""
        p = probability_of_code(values)[self.codes]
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
    """The general table and every object's classes, with the overrides applied (III-A.1).

    Given the grasp ids in array order, the object-independent classes of
    `derive_transition_classes`, the objects, the all-object overrides by (from, to) and the per-
    object ones by (object id, from, to), return the object-independent table (`general`: the
    derived classes with the all-object overrides) and every object's classes.

    An object only rules grasps in or out (binary, III-A.1), and its parts say where the hand
    is; per object, highest precedence last:
    - both grasps on one part: the object-independent class;
    - `part_slide`: on adjacent parts, complex when the grasps differ by one movement: the hand
      slides along the object (a linear step) with a loosened grip while it changes grasp, two
      movements, the object unstable in between;
    - `slide_and_regrasp`: on adjacent parts with two movements or more besides the slide:
      impossible, the hand slides in one grasp and re-forms the other on the new part, passing
      through a grasp there;
    - `parts_apart`: on parts that are not adjacent: impossible, the hand must let go;
    - the object's override, then `infeasible_grasp` (either grasp impossible on it).
    """
    n_grasps, n_objects = len(grasp_ids), len(objects)
    index = {g: i for i, g in enumerate(grasp_ids)}
    rule_names = tuple(sorted({rule.rule for rule in derived.values()} - {INTERMEDIATE_GRASP}))
    names = (*rule_names, INTERMEDIATE_GRASP, OVERRIDE, PART_SLIDE, SLIDE_AND_REGRASP,
             PARTS_APART, OBJECT_OVERRIDE, INFEASIBLE_GRASP)
    code = {name: np.int16(k) for k, name in enumerate(names)}
    direct = np.zeros((n_grasps, n_grasps), dtype=np.int8)
    direct_rule = np.zeros((n_grasps, n_grasps), dtype=np.int16)
    one_movement = np.zeros((n_grasps, n_grasps), dtype=bool)
    for (source, target), rule in derived.items():
        cell = index[source], index[target]
        direct[cell] = CLASS_CODES[rule.transition_class]
        direct_rule[cell] = code[rule.rule]
        one_movement[cell] = len(rule.movements) == 1
    general_override = np.full((n_grasps, n_grasps), -1, dtype=np.int8)
    for (source, target), cls in overrides.items():
        general_override[index[source], index[target]] = CLASS_CODES[cls]
    object_override = np.full((n_objects, n_grasps, n_grasps), -1, dtype=np.int8)
    position = {o.id: m for m, o in enumerate(objects)}
    for (object_id, source, target), cls in object_overrides.items():
        object_override[position[object_id], index[source], index[target]] = CLASS_CODES[cls]
    feasible = np.array([[g not in o.infeasible_grasps for g in grasp_ids] for o in objects],
                        dtype=bool).reshape(n_objects, n_grasps)
    impossible = np.int8(CLASS_CODES[TransitionClass.IMPOSSIBLE])
    general, general_rule = _decide(direct, direct_rule, [
        (general_override >= 0, general_override, code[OVERRIDE]),
    ])
    holds = part_holds(objects, grasp_ids)  # (M, N, P)
    same_part = np.einsum("mip,mjp->mij", holds, holds)
    adjacent = np.einsum("mip,mpq,mjq->mij", holds, part_adjacency(objects), holds) & ~same_part
    slide = adjacent & one_movement & (direct != impossible)
    shape = (n_objects, n_grasps, n_grasps)
    codes, rules = _decide(np.broadcast_to(general, shape), np.broadcast_to(general_rule, shape), [
        (slide, np.int8(CLASS_CODES[TransitionClass.COMPLEX]), code[PART_SLIDE]),
        (adjacent & ~slide, impossible, code[SLIDE_AND_REGRASP]),
        (~same_part & ~adjacent, impossible, code[PARTS_APART]),
        (object_override >= 0, object_override, code[OBJECT_OVERRIDE]),
        (~(feasible[:, :, None] & feasible[:, None, :]), impossible, code[INFEASIBLE_GRASP]),
    ])
    return ObjectClasses(codes=codes, rule=rules, rule_names=names, general=general,
                         general_rule=general_rule)


def _decide(
    codes: NDArray[np.int8], rules: NDArray[np.int16],
    layers: Sequence[tuple[NDArray[np.bool_], NDArray[np.int8] | np.int8, np.int16]],
) -> tuple[NDArray[np.int8], NDArray[np.int16]]:
    """Apply (where, class code, rule) layers in rising precedence: each decides its cells."""
    codes, rules = codes.copy(), rules.copy()
    for where, cls, rule in layers:
        codes = np.where(where, cls, codes).astype(np.int8)
        rules = np.where(where, rule, rules).astype(np.int16)
    return codes, rules
