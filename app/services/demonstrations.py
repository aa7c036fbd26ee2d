"""Recording and retracting demonstrations: log row and counts in one transaction (III-B.1)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from datetime import UTC, datetime

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.tables import CountRow, DemonstrationRow
from app.model.learning import DemonstrationError, Observation, novel_observations, observations
from app.services import claims, idempotency
from app.services.auth import Identity, log_write
from app.services.errors import Conflict, InvalidInput, NotFound
from app.services.lab_state import LabCache, LabSnapshot, bump_revision

MAX_SUBJECT_LENGTH = 128
MAX_NOTES_LENGTH = 4000


@dataclass(frozen=True, slots=True)
class ParentSetUpdate:
    """A parent set a demonstration changed, in grasp ids: state, goal and the observed action."""

    state: int
    goal: int
    action: int


@dataclass(frozen=True, slots=True)
class Recorded:
    """What a stored demonstration contributed."""

    demonstration: DemonstrationRow
    updated: list[ParentSetUpdate]
    novel: list[ParentSetUpdate]


def format_sequence(grasp_ids: Sequence[int]) -> str:
    """The stored form of a sequence: grasp ids joined by '-', e.g. '22-24-29'."""
    return "-".join(str(g) for g in grasp_ids)


def parse_sequence(text: str) -> list[int]:
    """Grasp ids of a stored or CSV sequence '22-24-29'."""
    try:
        return [int(part) for part in text.strip().split("-")]
    except ValueError:
        raise InvalidInput(
            f"sequence {text!r} is not grasp numbers joined by '-' (e.g. 22-24-29)", ("sequence",)
        ) from None


def clean_label(value: str, field: str, required: bool, limit: int) -> str:
    """A free-text field stripped, within `limit`, without control characters (422 naming it)."""
    cleaned = value.strip()
    if required and not cleaned:
        raise InvalidInput(f"{field} must not be empty", ("body", field))
    if len(cleaned) > limit:
        raise InvalidInput(f"{field} is longer than {limit} characters", ("body", field))
    if any(ord(c) < 32 and c not in "\t\n" for c in cleaned):
        raise InvalidInput(f"{field} must not contain control characters", ("body", field))
    return cleaned


def interpret(
    snapshot: LabSnapshot, object_id: str, sequence: Sequence[int]
) -> tuple[int, list[Observation]]:
    """Validate a demonstration against the catalog and the horizon; return object index and
    observations (grasp indices)."""
    catalog = snapshot.catalog
    object_index = catalog.object_index(object_id, ("body", "object"))
    indices = [catalog.grasp_index(g, ("body", "sequence", k)) for k, g in enumerate(sequence)]
    try:
        observed = observations(indices, snapshot.hyperparameters.horizon)
    except DemonstrationError as error:
        raise InvalidInput(str(error), ("body", "sequence")) from None
    return object_index, observed


def _updates(snapshot: LabSnapshot, observed: Sequence[Observation]) -> list[ParentSetUpdate]:
    ids = snapshot.catalog.grasps
    return [ParentSetUpdate(ids[o.state].id, ids[o.goal].id, ids[o.action].id) for o in observed]


def _add_counts(
    session: Session, object_id: str, updates: Sequence[ParentSetUpdate], delta: int
) -> None:
    """Add delta to N[object, state, goal, action] for each update (rows created on demand)."""
    for u in updates:
        row = session.get(CountRow, (object_id, u.state, u.goal, u.action))
        if row is None:
            if delta < 0:
                raise Conflict("stored counts disagree with the log; run `inhand db check`")
            session.add(
                CountRow(
                    object_id=object_id, state=u.state, goal=u.goal, action=u.action, count=delta
                )
            )
            session.flush()  # a chain can repeat an observation: the next get must find it
        else:
            row.count += delta


def record(
    *,
    session: Session,
    cache: LabCache,
    object_id: str,
    sequence: Sequence[int],
    subject: str,
    notes: str = "",
    operator: str = "",
    stream_id: str | None = None,
    identity: Identity | None = None,
) -> Recorded:
    """Store a demonstration and its counts, release the claim on its query and log the write;
    the cache learns of it when the session commits."""
    snapshot = cache.current()
    subject = clean_label(subject, "subject", True, MAX_SUBJECT_LENGTH)
    operator = clean_label(operator, "operator", False, MAX_SUBJECT_LENGTH)
    notes = clean_label(notes, "notes", False, MAX_NOTES_LENGTH)
    if stream_id is not None:
        stream_id = clean_label(stream_id, "stream_id", True, MAX_SUBJECT_LENGTH)
    object_index, observed = interpret(snapshot, object_id, sequence)
    updated = _updates(snapshot, observed)
    novel = _updates(snapshot, novel_observations(snapshot.model.success, object_index, observed))
    revision = bump_revision(session)
    grasp_ids = [updated[0].state] + [u.action for u in updated]
    row = DemonstrationRow(
        object_id=object_id,
        sequence=format_sequence(grasp_ids),
        start=grasp_ids[0],
        goal=grasp_ids[-1],
        subject=subject,
        operator=operator or (identity.name if identity else ""),
        notes=notes,
        created_at=datetime.now(UTC),
        token_id=identity.token_id if identity else None,
        stream_id=stream_id,
    )
    session.add(row)
    _add_counts(session, object_id, updated, +1)
    claims.release(session, object_id, grasp_ids[0], grasp_ids[-1])
    log_write(session, identity, "demonstration.record", f"{object_id} {row.sequence}")
    cache.advance_after_commit(session, revision, object_index, observed, +1)
    return Recorded(demonstration=row, updated=updated, novel=novel)


def retract(
    *, session: Session, cache: LabCache, demonstration_id: int, identity: Identity | None = None
) -> DemonstrationRow:
    """Mark a demonstration retracted and subtract exactly the counts it added."""
    revision = bump_revision(session)
    row = session.get(DemonstrationRow, demonstration_id)
    if row is None:
        raise NotFound(f"no demonstration {demonstration_id}", ("path", "demonstration_id"))
    if row.retracted_at is not None:
        raise Conflict(
            f"demonstration {demonstration_id} is already retracted", ("path", "demonstration_id")
        )
    snapshot = cache.current()
    object_index, observed = interpret(snapshot, row.object_id, parse_sequence(row.sequence))
    row.retracted_at = datetime.now(UTC)
    _add_counts(session, row.object_id, _updates(snapshot, observed), -1)
    log_write(session, identity, "demonstration.retract", str(demonstration_id))
    cache.advance_after_commit(session, revision, object_index, observed, -1)
    return row


def get(session: Session, demonstration_id: int) -> DemonstrationRow:
    """One demonstration by id."""
    row = session.get(DemonstrationRow, demonstration_id)
    if row is None:
        raise NotFound(f"no demonstration {demonstration_id}", ("path", "demonstration_id"))
    return row


def _utc(moment: datetime) -> datetime:
    """An aware UTC datetime (naive ones are taken as UTC), as the log stores them."""
    return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)


def list_page(
    session: Session,
    *,
    object_id: str | None = None,
    subject: str | None = None,
    include_retracted: bool = True,
    offset: int = 0,
    limit: int = 50,
    created_from: datetime | None = None,
    created_before: datetime | None = None,
    subject_prefix: str | None = None,
) -> tuple[list[DemonstrationRow], int]:
    """A page of demonstrations, newest first, and how many match in all (created in
    [created_from, created_before) when given; `subject_prefix` matches the start of the
    subject in any case, as an operator types it)."""
    query = select(DemonstrationRow)
    if object_id is not None:
        query = query.where(DemonstrationRow.object_id == object_id)
    if subject is not None:
        query = query.where(DemonstrationRow.subject == subject)
    if subject_prefix:
        query = query.where(DemonstrationRow.subject.istartswith(subject_prefix, autoescape=True))
    if created_from is not None:
        query = query.where(DemonstrationRow.created_at >= _utc(created_from))
    if created_before is not None:
        query = query.where(DemonstrationRow.created_at < _utc(created_before))
    if not include_retracted:
        query = query.where(DemonstrationRow.retracted_at.is_(None))
    total = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    rows = session.scalars(
        query.order_by(DemonstrationRow.id.desc()).offset(offset).limit(limit)
    ).all()
    return list(rows), int(total)


def answer(recorded: Recorded) -> dict[str, object]:
    """The public answer to a recorded demonstration (what a 201 carries)."""
    row = recorded.demonstration
    return {
        "id": row.id,
        "start": row.start,
        "goal": row.goal,
        "updated": [asdict(u) for u in recorded.updated],
        "novel": [asdict(u) for u in recorded.novel],
    }


def record_once(
    *,
    session: Session,
    cache: LabCache,
    idempotency_key: str | None,
    object_id: str,
    sequence: Sequence[int],
    subject: str,
    notes: str = "",
    operator: str = "",
    stream_id: str | None = None,
    identity: Identity | None = None,
) -> tuple[dict[str, object], bool]:
    """Record, or with an Idempotency-Key already answered, replay the first answer; returns
    the answer and whether it is a replay."""
    request = {
        "object": object_id,
        "sequence": list(sequence),
        "subject": subject,
        "notes": notes,
        "operator": operator,
    }
    if stream_id is not None:  # only when given, so that earlier keys keep their hashes
        request["stream_id"] = stream_id
    if idempotency_key is not None:
        stored = idempotency.reserve(session, idempotency_key, idempotency.request_hash(request))
        if stored is not None:
            return json.loads(stored.response), True
    recorded = record(
        session=session,
        cache=cache,
        object_id=object_id,
        sequence=sequence,
        subject=subject,
        notes=notes,
        operator=operator,
        stream_id=stream_id,
        identity=identity,
    )
    session.flush()
    result = answer(recorded)
    if idempotency_key is not None:
        idempotency.store(session, idempotency_key, 201, result)
    return result, False
