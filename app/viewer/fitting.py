"""Fit a hand posture to each allowed (object, grasp) pair from the grasp's taxonomy posture.

Method (after Pollard and Wolf's synthesis from an example posture, and GraspIt!'s auto-grasp):
1. Place the object by the placement rule (app/viewer/placement.py) on the grasp's taxonomy
   posture (seed_data/hand/postures.toml): the held part's grip point between the virtual
   fingers' frames, its long axis by the posture's hint, slid onto the palm in palm grasps, to
   CLEARANCE off it in the others (from afar in the power pad grasps, whose fingers curl round
   the object).
2. Close each digit the grasp holds with (holding.grasp_contacts, and the VF3 digits that may
   touch) until it touches: its joints move from a pre-shape (part way from the taxonomy
   posture towards the open hand, opened further while the digit is in the object) along the
   taxonomy posture's direction (every flexion joint alike for a finger curled round the
   object) and on to their limits; when a link meets the object, its joint and those before
   it stop and the joints after it go on (close-until-contact). The other digits keep the
   taxonomy posture, curled further or opened, whichever is nearer to it, until they are
   CLEARANCE off.
3. Search the object's pose (a pattern search over moves along the palm frame's axes and turns
   about the object's own axes) for the least violation of the holding check's conditions,
   closing the hand anew at each pose; again from the pose turned half about the opposition
   axis if none passes. Where the object then hides more than MAX_HIDDEN of the hand from the
   default view, the wrist is turned (hand and object together, the hold unchanged) by the
   least that shows it, else the object about its opposition axis.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import yourdfpy
from numpy.typing import NDArray
from viser import transforms as vtf

from app.model.taxonomy import Grasp, GraspObject
from app.viewer.holding import (
    ALONG_ANGLE,
    CONTACT_GAP,
    DIGITS,
    MAX_HIDDEN,
    PALM,
    SKIN_DEPTH,
    GraspContacts,
    HandShapes,
    HoldingCheck,
    along_angle,
    check_holding,
    digit_gaps,
    grasp_contacts,
    hidden_share,
)
from app.viewer.kinematics import (
    joint_angles,
    link_distances,
    link_transforms,
    object_signed_distance,
    posed_points,
)
from app.viewer.placement import (
    PALM_NORMAL,
    PALM_PAD_FRAME,
    Pose,
    frame_positions,
    hand_geometry,
    object_pose,
    slide_to_palm,
)
from app.viewer.postures import (
    JOINT_GROUPS,
    HandObject,
    HeldPosture,
    JointConfig,
    Posture,
    hand_object,
    joint_table,
)

TOUCH = 0.0005  # m; a link this close to the object touches it and stops
CLEARANCE = 0.005  # m; how far a digit (or the palm) that must not touch is kept off
TARGET = 0.0015  # m; the margin kept inside the check's tolerances
ALONG_MARGIN = np.radians(5.0)  # the margin kept inside the check's ALONG_ANGLE
STEP = np.radians(1.0)  # the largest joint move between two tested configurations
PRESHAPE = 0.5  # the pre-shape lies this share of the way from the taxonomy to the open hand
CURL_RATE = np.radians(35.0)  # a curling finger's flexion per unit of the closing path
REACH = 3.0  # joints may move on to this many times their taxonomy-minus-open offset
SEARCH_STEP = 0.006  # m; the pattern search's first move (turns: SEARCH_TURN per metre)
SEARCH_TURN = np.radians(15.0) / 0.006
SEARCH_MIN = 0.00075  # m; the search stops when its move is this small
SEARCH_ITERATIONS = 30
TARGET_HIDDEN = 0.05  # the margin kept below MAX_HIDDEN
WRIST_DEVIATIONS = tuple(np.radians([0.0, -15.0, -30.0, 10.0]))  # WRJ2 within its limits
WRIST_FLEXIONS = tuple(np.radians([0.0, 14.0, 28.0, -20.0, -40.0]))  # WRJ1 within its limits
BLOCKED = 0.002  # m; what the search counts for a digit that cannot close, being in the object
PALM_REACH = 0.01  # m; a palm grasp's object centre lies this far beyond the palm pad


@dataclass(frozen=True)
class FittedPosture:
    """A posture fitted to one pair: the joints, the object's pose and their holding check.

    The joints are in rad, the object's pose in the palm frame."""

    joints: JointConfig
    pose: Pose
    check: HoldingCheck


@dataclass(frozen=True)
class _Chain:
    """One digit's movable joints: their names, tree link indices, limits and descendants."""

    names: tuple[str, ...]
    links: tuple[int, ...]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    digit_links: NDArray[np.int64]
    point_mask: NDArray[np.bool_]


class Fitter:
    """Fits postures on one hand model (its shapes, its URDF and the open posture)."""

    def __init__(self, urdf: yourdfpy.URDF, shapes: HandShapes, open_joints: JointConfig
                 ) -> None:
        self.urdf = urdf
        self.shapes = shapes
        self.open = open_joints
        tree = shapes.tree
        self.palm = tree.index(PALM)
        limits = {joint.name: joint.limit for joint in urdf.robot.joints if joint.limit}
        self.chains: dict[str, _Chain] = {}
        for digit, names in JOINT_GROUPS.items():
            if digit not in DIGITS:
                continue
            links = tuple(tree.joints.index(name) for name in names)
            digit_links = np.array([i for i, d in enumerate(shapes.digit_of_link) if d == digit])
            self.chains[digit] = _Chain(
                names=names, links=links,
                lower=np.array([limits[n].lower for n in names]),
                upper=np.array([limits[n].upper for n in names]),
                digit_links=digit_links,
                point_mask=np.isin(shapes.samples.link_of_point, digit_links),
            )

    def _digit_gaps(self, digit: str, configs: NDArray[np.float64], base: JointConfig,
                    obj: HandObject, pose: Pose) -> NDArray[np.float64]:
        """Given (N, J) angles of a digit's joints on top of `base`, return (N, L) link gaps.

        Links of other digits have gap inf."""
        chain = self.chains[digit]
        tree = self.shapes.tree
        angles = np.repeat(joint_angles(tree, [base]), len(configs), axis=0)
        angles[:, list(chain.links)] = configs
        poses = link_transforms(tree, angles)
        poses = np.linalg.inv(poses[:, self.palm])[:, None] @ poses
        samples = self.shapes.samples
        owners = samples.link_of_point[chain.point_mask]
        transforms = poses[:, owners]
        local = samples.points[chain.point_mask]
        points = np.einsum("npij,pj->npi", transforms[..., :3, :3], local) + transforms[..., :3, 3]
        signed = object_signed_distance(obj, pose.rotation, pose.position, points.reshape(-1, 3))
        signed = signed.reshape(len(configs), -1) - samples.radii[chain.point_mask]
        gaps = np.full((len(configs), len(tree.links)), np.inf)
        for link in chain.digit_links:
            mask = owners == link
            if mask.any():
                gaps[:, link] = signed[:, mask].min(axis=1)
        return gaps

    def _path(self, chain: _Chain, start: NDArray, rate: NDArray, moving: NDArray
              ) -> NDArray[np.float64]:
        """Given start angles, rates and the moving joints, return the configurations to REACH.

        The configurations along the way are STEP apart, clipped at the limits."""
        span = np.abs(rate[moving]).max(initial=0.0)
        if span == 0.0:
            return start[None]
        count = int(np.ceil(REACH * span / STEP)) + 1
        s = np.linspace(0.0, REACH, count)[:, None]
        return np.clip(start + s * np.where(moving, rate, 0.0), chain.lower, chain.upper)

    def close(self, digit: str, taxonomy: JointConfig, base: JointConfig, obj: HandObject,
              pose: Pose, *, curled: bool) -> tuple[NDArray[np.float64], bool]:
        """Given a digit the grasp holds with, return its angles closed until contact.

        It closes along the taxonomy posture's direction, or for a finger curled round the object
        (grasps.csv finger_posture) every flexion joint at CURL_RATE, as GraspIt! closes a hand.
        Also returned: whether even its most open pre-shape was in the object (then it cannot
        close)."""
        chain = self.chains[digit]
        target = np.array([taxonomy[n] for n in chain.names])
        opened = np.array([self.open[n] for n in chain.names])
        rate = target - opened
        if curled and digit != "th":
            flexion = np.array([n[-2:] in ("J3", "J2", "J1") for n in chain.names])
            rate = np.where(flexion, CURL_RATE, rate)
        # The fingers' abduction joints (J4) keep the taxonomy's spread.
        moving = np.array([not n.endswith("J4") or n.startswith("TH") for n in chain.names])
        shares = np.linspace(PRESHAPE, 1.0, 6)[:, None]
        preshapes = np.concatenate([
            np.where(moving, target - shares * rate, target),
            np.where(moving, opened, target)[None],
            np.where(moving & (rate > 0), chain.lower, np.where(moving, opened, target))[None],
        ])
        preshapes = np.clip(preshapes, chain.lower, chain.upper)
        clearance = self._digit_gaps(digit, preshapes, base, obj, pose).min(axis=1)
        clear = clearance > TOUCH
        blocked = not clear.any()
        angles = preshapes[int(np.argmax(clearance)) if blocked else int(np.argmax(clear))]
        for _ in range(len(chain.names)):
            path = self._path(chain, angles, rate, moving)
            gaps = self._digit_gaps(digit, path, base, obj, pose)
            touching = gaps.min(axis=1) <= TOUCH
            if not touching.any():
                return path[-1], blocked
            first = int(np.argmax(touching))
            angles = path[first]
            moving = moving & ~self._chain_up_to(chain, int(np.argmin(gaps[first])))
            if not moving.any():
                break
        return angles, blocked

    def _chain_up_to(self, chain: _Chain, link: int) -> NDArray[np.bool_]:
        """Given a link, return which of the chain's joints move it (its own and before)."""
        ancestors = set()
        parents = self.shapes.tree.parents
        while link >= 0:
            ancestors.add(link)
            link = int(parents[link])
        return np.array([index in ancestors for index in chain.links])

    def clear(self, digit: str, taxonomy: JointConfig, base: JointConfig, obj: HandObject,
              pose: Pose, *, allowed: bool) -> NDArray[np.float64]:
        """Given a digit that must not touch, return angles that keep it so.

        A digit allowed to touch must not press in. The angles are the nearest the taxonomy
        posture's, curled or opened."""
        chain = self.chains[digit]
        target = np.array([taxonomy[n] for n in chain.names])
        opened = np.array([self.open[n] for n in chain.names])
        moving = np.array([not n.endswith("J4") or n.startswith("TH") for n in chain.names])
        shares = np.concatenate([np.linspace(1.0, REACH, 41), np.linspace(1.0, 0.0, 21)])
        rate = np.where(moving, target - opened, 0.0)
        curled = np.clip(target + (shares[:41, None] - 1.0) * np.where(
            moving, np.abs(rate) + np.radians(20.0), 0.0), chain.lower, chain.upper)
        uncurled = np.clip(opened + shares[41:, None] * rate, chain.lower, chain.upper)
        candidates = np.concatenate([curled, uncurled])
        gaps = self._digit_gaps(digit, candidates, base, obj, pose).min(axis=1)
        limit = -SKIN_DEPTH + TARGET if allowed else CONTACT_GAP + TARGET
        fine = gaps > limit
        if not fine.any():
            return candidates[int(np.argmax(gaps))]
        change = np.abs(candidates - target).sum(axis=1)
        return candidates[int(np.argmin(np.where(fine, change, np.inf)))]

    def grasp(self, contacts: GraspContacts, taxonomy: JointConfig, obj: HandObject,
              pose: Pose, *, curled: bool = False) -> tuple[JointConfig, int]:
        """Given the grasp's contacts, taxonomy posture and object pose, return the joints.

        Its digits are closed until contact, the others kept clear. Also returned: how many of its
        digits could not close, their every pre-shape being in the object."""
        joints = dict(taxonomy)
        blocked = 0
        for digit in DIGITS:
            chain = self.chains[digit]
            if digit in contacts.required | contacts.allowed:  # a VF3 digit rests on it too
                angles, stuck = self.close(digit, taxonomy, joints, obj, pose,
                                           curled=curled and digit in contacts.required)
                blocked += stuck
            else:
                angles = self.clear(digit, taxonomy, joints, obj, pose,
                                    allowed=digit in contacts.allowed)
            joints.update(zip(chain.names, map(float, angles), strict=True))
        return joints, blocked

    def violation(self, contacts: GraspContacts, joints: JointConfig, obj: HandObject,
                  pose: Pose) -> float:
        """Given a fitted configuration, return how far (m) it is from passing the holding check.

        The shortfalls of the distance conditions, each with TARGET to spare, are summed (0 when it
        passes), with an along digit's shortfall in angle counted as a turn of the search."""
        tree = self.shapes.tree
        poses = link_transforms(tree, joint_angles(tree, [joints]))[0]
        poses = np.linalg.inv(poses[self.palm]) @ poses
        points = posed_points(self.shapes.samples, poses)
        signed = object_signed_distance(obj, pose.rotation, pose.position, points)
        gaps = link_distances(self.shapes.samples, len(tree.links), signed)
        nearest = digit_gaps(self.shapes, gaps)
        held = nearest if obj.held is None else digit_gaps(self.shapes, link_distances(
            self.shapes.samples, len(tree.links),
            object_signed_distance(obj.held_part(), pose.rotation, pose.position, points)))
        total = float(np.maximum(0.0, -gaps - SKIN_DEPTH + TARGET).sum())
        for digit in (*DIGITS, PALM):
            required = digit in contacts.required if digit != PALM else contacts.palm
            if required:
                total += max(0.0, held[digit] - CONTACT_GAP + TARGET)
            elif digit not in contacts.allowed:
                total += max(0.0, CONTACT_GAP + TARGET - nearest[digit])
        if contacts.along is not None:
            angle = along_angle(self.shapes, poses, contacts.along, pose.rotation)
            total += max(0.0, angle - ALONG_ANGLE + ALONG_MARGIN) / SEARCH_TURN
        return total

    def initial_pose(self, contacts: GraspContacts, taxonomy: Posture, obj: HandObject, *,
                     curled: bool = False, flat: bool = True) -> Pose:
        """Given the grasp's taxonomy posture, return the object's pose by the placement rule.

        In palm grasps the object is turned to lie against the palm (if `flat`), moved along the
        fingers to face the palm pad and slid onto it. In the others it is slid off the palm to
        CLEARANCE, or, where the fingers curl round it (the power pad grasps), slid towards the palm
        to CLEARANCE: held deep in the hand, not at the fingertips."""
        pose = object_pose(self.urdf, taxonomy, obj)
        geometry = hand_geometry(self.urdf)
        if contacts.palm:
            # Against the palm: the opposition (the object's thickness) along the palm's
            # normal, so a slab lies flat in it and a cylinder's axis runs across it; a disk,
            # whose axis the hint sets along the normal, keeps the rule's turn.
            x = PALM_NORMAL
            hint = np.asarray(taxonomy.object_axis, dtype=float)
            z = hint - hint.dot(x) * x
            rotation = pose.rotation
            if flat and np.linalg.norm(z) > 0.5 * np.linalg.norm(hint):
                z /= np.linalg.norm(z)
                rotation = np.column_stack([x, np.cross(z, x), z])
            pad = frame_positions(self.urdf, taxonomy.joints, (PALM_PAD_FRAME,))[0]
            grip = np.asarray(obj.grip_point, dtype=float)
            centre = pose.position + pose.rotation @ grip
            centre[2] = pad[2] + PALM_REACH
            origin = slide_to_palm(self.urdf, obj, rotation, centre - rotation @ grip, touch=True)
            return Pose(position=origin, rotation=rotation)
        shift = 0.0
        for _ in range(12):
            position = pose.position + shift * PALM_NORMAL
            palm = object_signed_distance(obj, pose.rotation, position, geometry.palm_points)
            deficit = CLEARANCE + TARGET - float((palm - geometry.palm_radii).min())
            if (deficit <= 0.0 and not curled) or abs(deficit) < 1e-5:
                break
            shift += deficit
        return Pose(position=pose.position + shift * PALM_NORMAL, rotation=pose.rotation)

    def fit(self, grasp: Grasp, taxonomy: Posture, obj: HandObject) -> FittedPosture:
        """Given a grasp, its taxonomy posture and an allowed object, return the fitted posture.

        The search starts from the initial pose and, if no pose found there passes, from that pose
        turned half about the opposition axis (the object's far end, a ladle's bowl, on the other
        side), keeping the better. A palm grasp that fails from the pose against the palm is fitted
        again from the placement rule's own turn."""
        contacts = grasp_contacts(grasp)
        curled = grasp.finger_posture == "curled"

        def score(pose: Pose) -> tuple[float, JointConfig]:
            joints, blocked = self.grasp(contacts, taxonomy.joints, obj, pose, curled=curled)
            return self.violation(contacts, joints, obj, pose) + BLOCKED * blocked, joints

        fitted = self._fit_from(self.initial_pose(contacts, taxonomy, obj, curled=curled),
                                contacts, obj, score)
        if contacts.palm and not fitted.check.passed:
            turned = self.initial_pose(contacts, taxonomy, obj, flat=False)
            other = self._fit_from(turned, contacts, obj, score)
            if other.check.passed:
                return other
        return fitted

    def stored(self, grasp: Grasp, obj: HandObject, held: HeldPosture) -> FittedPosture:
        """Given a grasp, the held object and a stored posture of the pair, return it checked."""
        pose = Pose(position=np.array(held.position),
                    rotation=vtf.SO3(np.array(held.wxyz)).as_matrix())
        check = check_holding(self.shapes, grasp_contacts(grasp), held.joints, obj,
                              pose.rotation, pose.position)
        return FittedPosture(joints=dict(held.joints), pose=pose, check=check)

    def _fit_from(self, start: Pose, contacts: GraspContacts, obj: HandObject,
                  score) -> FittedPosture:  # type: ignore[no-untyped-def]
        """Given a starting pose, return the posture fitted from it (steps 2 and 3)."""
        best, best_joints, best_pose = self._search(start, obj, score)
        if best > 0.0:
            flipped = _turned(start, _turn(np.array([1.0, 0.0, 0.0]), np.pi), obj)
            other = self._search(flipped, obj, score)
            if other[0] < best:
                best, best_joints, best_pose = other
        if best == 0.0:
            best_pose, best_joints = self._least_hidden(best_pose, best_joints, obj, score)
        check = check_holding(self.shapes, contacts, best_joints, obj, best_pose.rotation,
                              best_pose.position)
        return FittedPosture(joints=best_joints, pose=best_pose, check=check)

    @staticmethod
    def _search(pose: Pose, obj: HandObject, score  # type: ignore[no-untyped-def]
                ) -> tuple[float, JointConfig, Pose]:
        """Given a starting pose, the object and a pose's score, return the search's best pose.

        Returned are the least score found, with its joints and pose."""
        best, best_joints = score(pose)
        step = SEARCH_STEP
        for _ in range(SEARCH_ITERATIONS):
            if best == 0.0 or step < SEARCH_MIN:
                break
            value, joints, moved = min(((v, j, p) for p in _moves(pose, step, obj)
                                        for v, j in [score(p)]), key=lambda trial: trial[0])
            if value < best:
                best, best_joints, pose = value, joints, moved
            else:
                step /= 2
        return best, best_joints, pose

    def _hidden(self, joints: JointConfig, obj: HandObject, pose: Pose) -> float:
        """The share of the hand the object hides from the default view."""
        tree = self.shapes.tree
        world = link_transforms(tree, joint_angles(tree, [joints]))[0]
        palm = world[self.palm]
        return hidden_share(self.shapes, world, obj, palm[:3, :3] @ pose.rotation,
                            palm[:3, :3] @ pose.position + palm[:3, 3])

    def _least_hidden(self, pose: Pose, joints: JointConfig, obj: HandObject,
                      score) -> tuple[Pose, JointConfig]:  # type: ignore[no-untyped-def]
        """Given a passing pose, return a passing pose that shows enough of the hand.

        The pose itself, unless the object hides too much of the hand from the default view: then
        the wrist turned (which moves the hand and object together, so the hold stays as it is), the
        least turn that shows enough; failing that, the passing turn of the object about its
        opposition axis that hides the least."""
        hidden = self._hidden(joints, obj, pose)
        if hidden <= MAX_HIDDEN:
            return pose, joints
        best = (hidden, pose, joints)
        wrists = sorted(
            ((deviation, flexion) for deviation in WRIST_DEVIATIONS for flexion in WRIST_FLEXIONS),
            key=lambda wrist: abs(wrist[0] - joints["WRJ2"]) + abs(wrist[1] - joints["WRJ1"]))
        for deviation, flexion in wrists:
            turned_joints = {**joints, "WRJ2": deviation, "WRJ1": flexion}
            share = self._hidden(turned_joints, obj, pose)
            if share < best[0]:
                best = (share, pose, turned_joints)
            if share <= MAX_HIDDEN - TARGET_HIDDEN:
                return pose, turned_joints
        for angle in np.radians([180.0, 90.0, -90.0, 45.0, -45.0, 135.0, -135.0]):
            turned = _turned(pose, _turn(np.array([1.0, 0.0, 0.0]), angle), obj)
            value, turned_joints = score(turned)
            if value == 0.0:
                share = self._hidden(turned_joints, obj, turned)
                if share < best[0]:
                    best = (share, turned, turned_joints)
                if share <= MAX_HIDDEN - TARGET_HIDDEN:
                    break
        return best[1], best[2]


def _turn(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Given a unit axis and an angle (rad), return the rotation matrix."""
    return vtf.SO3.exp(axis * angle).as_matrix()


def _turned(pose: Pose, turn: NDArray[np.float64], obj: HandObject) -> Pose:
    """Given a pose, a turn in the object's frame and the object, return the pose turned about
    the object's grip point (which stays where it is, between the fingers)."""
    grip = np.asarray(obj.grip_point, dtype=float)
    rotation = pose.rotation @ turn
    return Pose(position=pose.position + pose.rotation @ grip - rotation @ grip,
                rotation=rotation)


def _moves(pose: Pose, step: float, obj: HandObject) -> Iterable[Pose]:
    """Given a pose, a step (m) and the object, return the poses one step away from it.

    Each is moved by the step along one of the palm frame's axes, or turned by SEARCH_TURN * step
    about one of the object's own axes through its grip point."""
    for axis in np.eye(3):
        for sign in (1.0, -1.0):
            yield Pose(position=pose.position + sign * step * axis, rotation=pose.rotation)
            yield _turned(pose, _turn(axis, sign * SEARCH_TURN * step), obj)


HEADER = """\
# Hand postures fitted to every allowed (object, grasp) pair, with the object's pose.
#
# GENERATED by `inhand viewer fit`; do not edit by hand. NOT MEASURED DATA: computed from
# seed_data/hand/postures.toml (each grasp's taxonomy posture, authored from the Feix pictures),
# seed_data/hand/objects.toml (the objects' primitives), seed_data/grasps.csv (which digits and
# whether the palm touch) and the pairs seed_data/objects.toml allows (a grasp on an object
# unless the object rules it out), by the method of app/viewer/fitting.py:
# 1. the object is placed by the placement rule on the taxonomy posture (the grip point of the
#    part the grasp holds, seed_data/objects.toml's parts and seed_data/hand/objects.toml's
#    grips, between the virtual fingers' frames, its long axis by the posture's hint, onto the
#    palm in palm grasps, 5 mm off it in the others);
# 2. each digit the grasp holds with (its VF2 digits, the thumb unless grasps.csv says it does
#    not touch, the index in side opposition) closes from a pre-shape along the taxonomy
#    posture's direction until it touches (close-until-contact as GraspIt!'s auto-grasp: a link
#    that meets the object stops its joint and those before it, the joints after it go on);
#    the other digits keep the taxonomy posture, curled further or opened until 5 mm off;
# 3. a pattern search over the object's pose (moves along the palm's axes, turns about the
#    object's axes through the grip point) closing the hand anew at each pose, for the pose that
#    passes the holding check (app/viewer/holding.py: the digits touch the held part) with 1.5 mm
#    to spare (again from the pose turned half about
#    the opposition axis if none does); where the object hides more than half of the hand from
#    the viewer's default camera, the wrist turned by the least that shows it.
# tests/viewer/test_held_postures.py checks every pair with the holding check.
#
# Per pair: object, grasp; joint angles in DEGREES, one list per digit as in postures.toml
# (wr, ff, mf, rf, lf, th); the object's pose in the palm frame: position in metres, rotation
# as a unit quaternion wxyz; passes: whether the pair passed the holding check when fitted.
"""


def held_postures_text(fits: Iterable[tuple[str, int, FittedPosture]]) -> str:
    """Given fitted postures by object id and grasp id, return the held-postures TOML."""
    lines = [HEADER]
    for object_id, grasp_id, fitted in fits:
        wxyz = vtf.SO3.from_matrix(fitted.pose.rotation).wxyz
        lines.append("[[held]]")
        lines.append(f'object = "{object_id}"')
        lines.append(f"grasp = {grasp_id}")
        lines.append(f"passes = {'true' if fitted.check.passed else 'false'}")
        for group, values in joint_table(fitted.joints).items():
            lines.append(f"{group} = [{', '.join(_number(v) for v in values)}]")
        lines.append(f"position = [{', '.join(_number(v, 6) for v in fitted.pose.position)}]")
        lines.append(f"wxyz = [{', '.join(_number(v, 6) for v in wxyz)}]")
        lines.append("")
    return "\n".join(lines)


def _number(value: float, digits: int = 2) -> str:
    """Given a number, return it rounded to `digits` decimals without trailing zeros."""
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def held_object(grasp_object: GraspObject, grasp_id: int) -> HandObject:
    """Given a seed object and a grasp possible on it, return its primitives held by the part
    the grasp holds (seed_data/objects.toml's parts, seed_data/hand/objects.toml's grips)."""
    part = grasp_object.part_of(grasp_id)
    return hand_object(grasp_object.id).holding(None if part is None else part.name)


def allowed_pairs(objects: Sequence[GraspObject], grasps: Sequence[Grasp]) -> list[tuple[str, int]]:
    """Return every (object id, grasp id) an object allows, in the objects' and grasps' order."""
    return [(obj.id, grasp.id) for obj in objects for grasp in grasps
            if grasp.id not in obj.infeasible_grasps]
