"""A demonstration's grasp sequence proposed from a data-glove stream, and glove calibration.

Per-subject calibration as well: app.model.glove.recognition on the stored postures
(seed_data/hand/postures.toml, read through the viewer's loader) or on the subject's own, with the
object's ruled-out grasps weighed down. Recognition stores nothing; a calibration replaces the
subject's postures.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from datetime import UTC, datetime

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel
from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from app.db.tables import SubjectPostureRow
from app.errors import InvalidInput, NotFound
from app.model.glove.calibration import calibration_holds, subject_templates
from app.model.glove.recognition import (
    CALIBRATED_SPREAD,
    POSTURE_SPREAD,
    Candidates,
    Hold,
    log_prior,
    recognise,
)
from app.model.glove.segmentation import SegmentationSettings
from app.services.auth import Identity, log_write
from app.services.glove.mapping import GloveMapping
from app.services.glove.streams import JointStream, RawStream, to_joints
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_NAME_LENGTH, clean_text
from app.viewer.postures import GRASP_IDS, JOINT_NAMES, default_postures

#: The wrist places the hand; a Feix type is a shape of the fingers and thumb (every stored
#: posture has the wrist at 0). Recognition leaves the wrist out and reports it as ignored.
POSITIONING_JOINTS = ("WRJ2", "WRJ1")
RECOGNISED_JOINTS = tuple(j for j in JOINT_NAMES if j not in POSITIONING_JOINTS)
#: Index of the open hand among the candidates, after the 33 grasps.
OPEN_HAND = len(GRASP_IDS)
ALTERNATIVES = 4
SEGMENTATION = SegmentationSettings()


class GraspPosturePublic(BaseModel):
    """A grasp's stored posture: angles (rad) in the order of HandPublic.joints."""

    grasp: int
    name: str
    q: list[float]


class GloveChannelPublic(BaseModel):
    """A channel of the lab's glove mapping and the model joint it gives."""

    channel: str
    joint: str
    scale: float
    offset: float


class HandPublic(BaseModel):
    """The vocabulary a glove stream is given in.

    The model's joints, their units, the joints recognition uses, each grasp's posture, and the
    lab's glove mapping.
    """

    joints: list[str]
    units: str
    recognised_joints: list[str]
    open: list[float]
    postures: list[GraspPosturePublic]
    mapping: str
    mapping_units: str
    channels: list[GloveChannelPublic]
    ignored_channels: list[str]


class AlternativePublic(BaseModel):
    """Another grasp a segment may be, with its posterior probability."""

    grasp: int
    score: float


class RecognisedSegmentPublic(BaseModel):
    """A held grasp: when, which, how sure, the runners-up, and whether the object rules it out.

    When (s, stream clock), which grasp, its posterior probability (confidence), the next most
    probable grasps, frames averaged, and whether the object rules the grasp out (kept: the evidence
    outweighed the prior).
    """

    start_s: float
    end_s: float
    grasp: int
    confidence: float
    alternatives: list[AlternativePublic]
    frames: int
    ruled_out: bool


class RestPublic(BaseModel):
    """A stretch of the stream (s) in which the hand rested open."""

    start_s: float
    end_s: float


class JointUsePublic(BaseModel):
    """The model joints recognition used, those it lacked, and channels it did not use."""

    used: list[str]
    missing: list[str]
    ignored: list[str]


class RecognitionPublic(BaseModel):
    """The proposed sequence (repeats collapsed), its segments, rests and what it rests on.

    One segment per grasp of it, the open-hand rests, and what the proposal rests on.
    """

    stream_id: str
    object: str | None
    subject: str | None
    templates: str
    sequence: list[int]
    segments: list[RecognisedSegmentPublic]
    rests: list[RestPublic]
    joints: JointUsePublic
    frames: int
    duration_s: float
    noise_deg: float
    reason: str | None


class CalibratedPosturePublic(BaseModel):
    """A grasp as the subject held it.

    Angles (rad) by model joint, and the hold it came from (None for a stored calibration, which
    keeps only the frames averaged).
    """

    grasp: int
    angles: dict[str, float]
    frames: int
    start_s: float | None = None
    end_s: float | None = None


class SubjectCalibrationPublic(BaseModel):
    """A subject's glove calibration."""

    subject: str
    stream_id: str
    calibrated_at: datetime
    postures: list[CalibratedPosturePublic]


def hand(mapping: GloveMapping) -> HandPublic:
    """The hand model's joints and every grasp's stored posture, and the lab's mapping."""
    postures = default_postures()
    return HandPublic(
        joints=list(JOINT_NAMES), units="radians", recognised_joints=list(RECOGNISED_JOINTS),
        open=[postures.open.joints[j] for j in JOINT_NAMES],
        postures=[GraspPosturePublic(grasp=g, name=postures.grasps[g].name,
                                     q=[postures.grasps[g].joints[j] for j in JOINT_NAMES])
                  for g in GRASP_IDS],
        mapping=mapping.source, mapping_units=mapping.units,
        channels=[GloveChannelPublic(channel=name, joint=c.joint, scale=c.scale,
                                     offset=c.offset)
                  for name, c in mapping.channels.items()],
        ignored_channels=sorted(mapping.ignored))


def stored_templates(joints: Sequence[str]) -> NDArray[np.float64]:
    """(34, J) stored postures on `joints`: grasps 1..33, then the open hand."""
    postures = default_postures()
    rows = [postures.grasps[g] for g in GRASP_IDS] + [postures.open]
    return np.array([[p.joints[j] for j in joints] for p in rows])


def candidates(
    joints: Sequence[str], ruled_out: frozenset[int] = frozenset(),
    measured: NDArray[np.float64] | None = None,
) -> Candidates:
    """The 33 grasps and the open hand on `joints`.

    The stored postures, or the subject's templates from their measured angles (34, J), with the
    object's ruled-out grasps.
    """
    stored = stored_templates(joints)
    mask = np.array([g in ruled_out for g in GRASP_IDS] + [False])
    if measured is None:
        return Candidates(templates=stored, log_prior=log_prior(mask), spread=POSTURE_SPREAD)
    return Candidates(templates=subject_templates(stored, measured), log_prior=log_prior(mask),
                      spread=CALIBRATED_SPREAD)


def _recognised(stream: JointStream) -> tuple[list[str], NDArray[np.float64]]:
    """The finger and thumb joints of a stream and their angles (F, J); 422 if it has none."""
    used = [j for j in stream.joints if j in RECOGNISED_JOINTS]
    if not used:
        raise InvalidInput("no finger or thumb joint among the channels; allowed: "
                           f"{', '.join(RECOGNISED_JOINTS)} or the glove mapping's channels",
                           ("body", "joints"))
    return used, stream.angles[:, [stream.joints.index(j) for j in used]]


def _subject_measured(
    session: Session, subject: str, joints: Sequence[str]
) -> NDArray[np.float64] | None:
    """(34, J) the subject's calibrated angles on `joints`, or None without a calibration.

    NaN where not measured, always on the open hand.
    """
    rows = session.scalars(select(SubjectPostureRow).where(SubjectPostureRow.subject == subject))
    measured = np.full((OPEN_HAND + 1, len(joints)), np.nan)
    found = False
    for row in rows:
        angles = json.loads(row.angles)
        measured[GRASP_IDS.index(row.grasp_id)] = [angles.get(j, np.nan) for j in joints]
        found = True
    return measured if found else None


def _grasp(label: int) -> int:
    """The grasp id of a candidate index below OPEN_HAND."""
    return GRASP_IDS[label]


def _segment(
    hold: Hold, times: NDArray[np.float64], ruled_out: frozenset[int]
) -> RecognisedSegmentPublic:
    """A hold in grasp ids and seconds, with its best alternatives among the grasps."""
    grasp_posterior = hold.posterior[:OPEN_HAND]
    ranked = [int(k) for k in np.argsort(-grasp_posterior, kind="stable") if k != hold.label]
    return RecognisedSegmentPublic(
        start_s=float(times[hold.start]), end_s=float(times[hold.stop - 1]),
        grasp=_grasp(hold.label), confidence=float(hold.posterior[hold.label]),
        alternatives=[AlternativePublic(grasp=_grasp(k), score=float(grasp_posterior[k]))
                      for k in ranked[:ALTERNATIVES]],
        frames=hold.frames, ruled_out=_grasp(hold.label) in ruled_out)


def recognise_stream(
    *, session: Session, snapshot: LabSnapshot, raw: RawStream, mapping: GloveMapping,
    object_id: str | None, subject: str | None, where: str = "body",
) -> RecognitionPublic:
    """Propose the grasp sequence of a stream.

    Object and subject are optional (their errors are located in `where`: "body" or "query").
    """
    ruled_out: frozenset[int] = frozenset()
    if object_id is not None:
        index = snapshot.catalog.index_of_object(object_id, (where, "object"))
        ruled_out = snapshot.catalog.objects[index].infeasible_grasps
    if subject is not None:
        subject = clean_text(subject, "subject", limit=MAX_NAME_LENGTH, required=True)
    stream = to_joints(raw, mapping)
    used, angles = _recognised(stream)
    measured = _subject_measured(session, subject, used) if subject is not None else None
    found = recognise(stream.times, angles, candidates(used, ruled_out, measured), OPEN_HAND,
                      SEGMENTATION)
    segments = [_segment(h, stream.times, ruled_out) for h in found.holds]
    rests = [RestPublic(start_s=float(stream.times[r.start]),
                        end_s=float(stream.times[r.stop - 1]))
             for r in found.rests]
    reason = None
    if not segments:
        reason = ("the hand only rested open" if rests else
                  f"no hold: the hand never stayed still for {SEGMENTATION.min_hold_s:g} s")
    return RecognitionPublic(
        stream_id=stream.stream_id, object=object_id, subject=subject,
        templates="postures" if measured is None else "subject",
        sequence=[s.grasp for s in segments], segments=segments, rests=rests,
        joints=JointUsePublic(
            used=used, missing=[j for j in RECOGNISED_JOINTS if j not in used],
            ignored=[*stream.ignored, *(j for j in stream.joints if j in POSITIONING_JOINTS)]),
        frames=len(stream.times), duration_s=float(stream.times[-1] - stream.times[0]),
        noise_deg=float(np.degrees(np.median(found.noise))), reason=reason)


def parse_grasps(text: str, location: tuple[str, ...]) -> list[int]:
    """Grasp ids of a list such as '24,14,27', from a query or a CLI option.

    Bad input raises InvalidInput naming `location`.
    """
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise InvalidInput(f"grasps {text!r} is not grasp numbers joined by ',' (e.g. 24,14,27)",
                           location) from None


def _check_grasps(grasps: Sequence[int], where: str) -> None:
    if not grasps:
        raise InvalidInput("name the grasps held, in order", (where, "grasps"))
    seen: set[int] = set()
    for k, grasp in enumerate(grasps):
        if grasp not in GRASP_IDS:
            raise InvalidInput(f"unknown grasp {grasp!r}; allowed: integers 1-33 (the Feix "
                               "taxonomy numbers)", (where, "grasps", k))
        if grasp in seen:
            raise InvalidInput(f"grasp {grasp} is named twice; hold each grasp once",
                               (where, "grasps", k))
        seen.add(grasp)


def calibrate(
    *, session: Session, raw: RawStream, mapping: GloveMapping, subject: str,
    grasps: Sequence[int], identity: Identity | None = None, where: str = "body",
) -> SubjectCalibrationPublic:
    """Store the subject's postures from a stream in which they held `grasps` in that order.

    Open-hand rests between them are allowed; this replaces any earlier calibration.
    """
    subject = clean_text(subject, "subject", limit=MAX_NAME_LENGTH, required=True)
    _check_grasps(grasps, where)
    stream = to_joints(raw, mapping)
    used, angles = _recognised(stream)
    pieces, means = calibration_holds(stream.times, angles, candidates(used), OPEN_HAND,
                                      SEGMENTATION)
    if len(pieces) != len(grasps):
        spans = ", ".join(f"{stream.times[a]:.2f}-{stream.times[b - 1]:.2f} s" for a, b in pieces)
        raise InvalidInput(
            f"the stream holds {len(pieces)} grasp(s) ({spans or 'none'}) but {len(grasps)} "
            f"are named; hold each still for at least {SEGMENTATION.min_hold_s:g} s, in the "
            "order named, and open the hand between them", (where, "grasps"))
    now = datetime.now(UTC)
    session.execute(delete(SubjectPostureRow).where(SubjectPostureRow.subject == subject))
    postures = []
    for grasp, (start, stop), mean in zip(grasps, pieces, means, strict=True):
        angles_by_joint = dict(zip(used, (float(a) for a in mean), strict=True))
        session.add(SubjectPostureRow(
            subject=subject, grasp_id=grasp, angles=json.dumps(angles_by_joint),
            frames=int(stop - start), stream_id=stream.stream_id, calibrated_at=now,
            token_id=identity.token_id if identity else None))
        postures.append(CalibratedPosturePublic(
            grasp=grasp, angles=angles_by_joint, frames=int(stop - start),
            start_s=float(stream.times[start]), end_s=float(stream.times[stop - 1])))
    log_write(session, identity, "calibration.record", f"{subject} {len(grasps)} grasps")
    return SubjectCalibrationPublic(subject=subject, stream_id=stream.stream_id,
                                    calibrated_at=now, postures=postures)


def calibration(session: Session, subject: str) -> SubjectCalibrationPublic:
    """The subject's stored calibration (404 without one)."""
    rows = list(session.scalars(select(SubjectPostureRow)
                                .where(SubjectPostureRow.subject == subject)
                                .order_by(SubjectPostureRow.grasp_id)))
    if not rows:
        raise NotFound(f"no glove calibration for subject {subject!r}", ("path", "subject"))
    return SubjectCalibrationPublic(
        subject=subject, stream_id=rows[0].stream_id, calibrated_at=rows[0].calibrated_at,
        postures=[CalibratedPosturePublic(grasp=r.grasp_id, angles=json.loads(r.angles),
                                          frames=r.frames) for r in rows])


def forget_calibration(
    *, session: Session, subject: str, identity: Identity | None = None
) -> SubjectCalibrationPublic:
    """Delete the subject's calibration and return what it was (404 without one)."""
    removed = calibration(session, subject)
    session.execute(delete(SubjectPostureRow).where(SubjectPostureRow.subject == subject))
    log_write(session, identity, "calibration.delete", subject)
    return removed
