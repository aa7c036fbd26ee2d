"""Recording and retracting demonstrations: log row and counts in one transaction (III-B.1)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import TypeVar

from pydantic import BaseModel, Field
from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session

from app.db.demonstration_write import DemonstrationWrite, store_demonstrations
from app.db.repository import bump_revision, subtract_counts
from app.db.tables import DemonstrationRow
from app.errors import Conflict, InvalidInput, NotFound
from app.model.learning import DemonstrationError, Observation, novel_observations, observations
from app.services import idempotency
from app.services.auth import Identity, log_write
from app.services.lab.cache import LabCache
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_NAME_LENGTH, MAX_TEXT_LENGTH, clean_text
from app.services.public import Page


class ParentSetUpdate(BaseModel):
    """A parent set a demonstration changed, in grasp ids: state, goal and the observed action."""

    state: int
    goal: int
    action: int


class DemonstrationRecorded(BaseModel):
    """What a stored demonstration contributed.

    The parent sets it updated, and those whose observed action the expert called impossible
    (novel).
    """

    id: int
    start: int
    goal: int
    updated: list[ParentSetUpdate]
    novel: list[ParentSetUpdate]

    @property
    def grasps(self) -> list[int]:
        """The stored sequence (holds collapsed)."""
        return _visited(self.updated)


class DemonstrationPublic(BaseModel):
    """One demonstration of the log; a retracted one keeps its record, marked."""

    id: int
    object: str
    sequence: list[int]
    start: int
    goal: int
    subject: str
    operator: str
    notes: str
    created_at: datetime
    retracted_at: datetime | None
    stream_id: str | None = Field(default=None, description=(
        "the data-glove stream the sequence was recognised from, if it was"))

    @classmethod
    def from_row(cls, row: DemonstrationRow) -> DemonstrationPublic:
        """The public form of a stored demonstration."""
        return cls(id=row.id, object=row.object_id, sequence=parse_sequence(row.sequence),
                   start=row.start, goal=row.goal, subject=row.subject, operator=row.operator,
                   notes=row.notes, created_at=row.created_at, retracted_at=row.retracted_at,
                   stream_id=row.stream_id)


class DemonstrationPage(Page[DemonstrationPublic]):
    """A page of the log, newest first, and how many demonstrations match in all."""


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


def checked_observations(
    snapshot: LabSnapshot, object_id: str, sequence: Sequence[int]
) -> tuple[int, list[Observation]]:
    """Validate a demonstration against the catalog and the horizon.

    Return object index and observations (grasp indices).
    """
    catalog = snapshot.catalog
    object_index = catalog.index_of_object(object_id, ("body", "object"))
    indices = [catalog.index_of_grasp(g, ("body", "sequence", k)) for k, g in enumerate(sequence)]
    try:
        observed = observations(indices, snapshot.hyperparameters.horizon)
    except DemonstrationError as error:
        raise InvalidInput(str(error), ("body", "sequence")) from None
    return object_index, observed


def _visited(updates: Sequence[ParentSetUpdate]) -> list[int]:
    """The grasps a demonstration went through (holds collapsed).

    The first state, then each observed action.
    """
    return [updates[0].state, *(u.action for u in updates)]


def _updates(snapshot: LabSnapshot, observed: Sequence[Observation]) -> list[ParentSetUpdate]:
    ids = snapshot.catalog.grasps
    return [ParentSetUpdate(state=ids[o.state].id, goal=ids[o.goal].id, action=ids[o.action].id)
            for o in observed]


def _subtract_counts(
    session: Session, object_id: str, updates: Sequence[ParentSetUpdate]
) -> None:
    """Take away what a demonstration's updates added to the counts N (eq. 17).

    N[object, state, goal, action]; Conflict if a count would fall below zero.
    """
    if not subtract_counts(session, Counter((object_id, u.state, u.goal, u.action)
                                            for u in updates)):
        raise Conflict("stored counts disagree with the log; run `inhand db check`")


@dataclass(frozen=True, slots=True)
class Recording:
    """A demonstration to store, as submitted (grasp and object ids)."""

    object_id: str
    sequence: Sequence[int]
    subject: str
    notes: str = ""
    operator: str = ""
    stream_id: str | None = None

    def request(self) -> dict[str, object]:
        """The submission as the Idempotency-Key's hash covers it."""
        fields: dict[str, object] = {"object": self.object_id, "sequence": list(self.sequence),
                                     "subject": self.subject, "notes": self.notes,
                                     "operator": self.operator}
        if self.stream_id is not None:  # only when given, so that earlier keys keep their hashes
            fields["stream_id"] = self.stream_id
        return fields


@dataclass(frozen=True, slots=True)
class _Checked:
    """A recording validated against the catalog: cleaned texts, indices and updates."""

    recording: Recording
    object_index: int
    observed: list[Observation]
    updated: list[ParentSetUpdate]
    novel: list[ParentSetUpdate]


def _check(snapshot: LabSnapshot, r: Recording) -> _Checked:
    """Validate one recording (InvalidInput naming the body field)."""
    subject = clean_text(r.subject, "subject", limit=MAX_NAME_LENGTH, required=True)
    operator = clean_text(r.operator, "operator", limit=MAX_NAME_LENGTH)
    notes = clean_text(r.notes, "notes", limit=MAX_TEXT_LENGTH)
    stream_id = (None if r.stream_id is None else
                 clean_text(r.stream_id, "stream_id", limit=MAX_NAME_LENGTH, required=True))
    object_index, observed = checked_observations(snapshot, r.object_id, r.sequence)
    return _Checked(
        Recording(r.object_id, r.sequence, subject, notes, operator, stream_id), object_index,
        observed, _updates(snapshot, observed),
        _updates(snapshot, novel_observations(snapshot.model.success, object_index, observed)))


def _store(
    session: Session, cache: LabCache, recordings: Sequence[Recording],
    identity: Identity | None, *, batch: bool,
) -> list[DemonstrationRecorded]:
    """Bump the revision, validate the recordings, store them; the cache learns at commit.

    Validate against the model just before it (nothing can move it now: `db.demonstration_write`),
    then store them in a few driver calls (log rows, counts, claims released, write log); the cache
    learns of them, in one update, when the session commits. In a batch the first bad recording is
    named by its index (InvalidInput at ("body", "recordings", index, field...)).
    """
    revision = bump_revision(session)
    snapshot = cache.as_of(revision - 1)
    checked = []
    for index, recording in enumerate(recordings):
        try:
            checked.append(_check(snapshot, recording))
        except InvalidInput as error:
            if not batch:
                raise
            raise InvalidInput(f"recordings[{index}]: {error.message}",
                               ("body", "recordings", index, *error.location[1:])) from None
    operator = identity.name if identity else ""
    writes, visited = [], []
    for c in checked:
        r, grasp_ids = c.recording, _visited(c.updated)
        sequence = format_sequence(grasp_ids)
        visited.append(grasp_ids)
        writes.append(DemonstrationWrite(
            object_id=r.object_id, sequence=sequence, start=grasp_ids[0], goal=grasp_ids[-1],
            subject=r.subject, operator=r.operator or operator, notes=r.notes,
            stream_id=r.stream_id, counts=Counter((u.state, u.goal, u.action) for u in c.updated),
            target=f"{r.object_id} {sequence}"))
    ids = store_demonstrations(
        session, writes, created_at=datetime.now(UTC),
        token_id=identity.token_id if identity else None, action="demonstration.record")
    cache.advance_all_after_commit(session, revision,
                                   [(c.object_index, c.observed) for c in checked], +1)
    return [DemonstrationRecorded(id=i, start=g[0], goal=g[-1], updated=c.updated, novel=c.novel)
            for i, g, c in zip(ids, visited, checked)]


def record(
    *, session: Session, cache: LabCache, recording: Recording, identity: Identity | None = None,
) -> DemonstrationRecorded:
    """Store a demonstration and its counts, release its query's claim and log the write.

    The cache learns of it when the session commits.
    """
    return _store(session, cache, [recording], identity, batch=False)[0]


def record_batch(
    *, session: Session, cache: LabCache, recordings: Sequence[Recording],
    identity: Identity | None = None,
) -> list[DemonstrationRecorded]:
    """Store demonstrations all or none, in the session's one transaction and under one revision.

    Every recording is checked before any is stored (a bad one rolls the whole transaction
    back); the first bad one is named by its index (InvalidInput at ("body", "recordings",
    index, field...)).
    """
    return _store(session, cache, recordings, identity, batch=True) if recordings else []


def retract(
    *, session: Session, cache: LabCache, demonstration_id: int, identity: Identity | None = None
) -> DemonstrationPublic:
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
    object_index, observed = checked_observations(snapshot, row.object_id,
                                                  parse_sequence(row.sequence))
    row.retracted_at = datetime.now(UTC)
    _subtract_counts(session, row.object_id, _updates(snapshot, observed))
    log_write(session, identity, "demonstration.retract", str(demonstration_id))
    cache.advance_after_commit(session, revision, object_index, observed, -1)
    return DemonstrationPublic.from_row(row)


def get(session: Session, demonstration_id: int) -> DemonstrationPublic:
    """One demonstration by id."""
    row = session.get(DemonstrationRow, demonstration_id)
    if row is None:
        raise NotFound(f"no demonstration {demonstration_id}", ("path", "demonstration_id"))
    return DemonstrationPublic.from_row(row)


def _utc(moment: datetime) -> datetime:
    """An aware UTC datetime (naive ones are taken as UTC), as the log stores them."""
    return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)


@dataclass(frozen=True, slots=True)
class DemonstrationFilter:
    """Which demonstrations of the log a listing or an export covers (None: any)."""

    object_id: str | None = None
    subject: str | None = None
    #: Matches the start of the subject in any case, as an operator types it.
    subject_prefix: str | None = None
    include_retracted: bool = True
    #: Created in [created_from, created_before) when given.
    created_from: datetime | None = None
    created_before: datetime | None = None

    def where(self, query: Select[tuple[DemonstrationRow]]) -> Select[tuple[DemonstrationRow]]:
        """The query narrowed to the demonstrations this filter covers."""
        if self.object_id is not None:
            query = query.where(DemonstrationRow.object_id == self.object_id)
        if self.subject is not None:
            query = query.where(DemonstrationRow.subject == self.subject)
        if self.subject_prefix:
            query = query.where(
                DemonstrationRow.subject.istartswith(self.subject_prefix, autoescape=True))
        if self.created_from is not None:
            query = query.where(DemonstrationRow.created_at >= _utc(self.created_from))
        if self.created_before is not None:
            query = query.where(DemonstrationRow.created_at < _utc(self.created_before))
        if not self.include_retracted:
            query = query.where(DemonstrationRow.retracted_at.is_(None))
        return query


def list_page(
    session: Session, filters: DemonstrationFilter = DemonstrationFilter(), *, offset: int = 0,
    limit: int = 50,
) -> DemonstrationPage:
    """A page of the demonstrations `filters` covers, newest first, and how many in all."""
    query = filters.where(select(DemonstrationRow))
    total = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    rows = session.scalars(
        query.order_by(DemonstrationRow.id.desc()).offset(offset).limit(limit)
    ).all()
    return DemonstrationPage(items=[DemonstrationPublic.from_row(r) for r in rows],
                             total=int(total), offset=offset, limit=limit)


def record_once(
    *, session: Session, cache: LabCache, idempotency_key: str | None, recording: Recording,
    identity: Identity | None = None,
) -> tuple[DemonstrationRecorded, bool]:
    """Record, or with an Idempotency-Key already answered, replay the first answer.

    Returns the answer and whether it is a replay.
    """
    return _once(session, idempotency_key, recording.request, DemonstrationRecorded,
                 lambda: record(session=session, cache=cache, recording=recording,
                                identity=identity))


Answer = TypeVar("Answer", bound=BaseModel)


class DemonstrationBatchRecorded(BaseModel):
    """What each demonstration of a batch contributed, in the order submitted."""

    recorded: list[DemonstrationRecorded]


def record_batch_once(
    *, session: Session, cache: LabCache, idempotency_key: str | None,
    recordings: Sequence[Recording], identity: Identity | None = None,
) -> tuple[DemonstrationBatchRecorded, bool]:
    """Record a batch, or with an Idempotency-Key already answered, replay the first answer.

    Returns the answer and whether it is a replay.
    """
    return _once(session, idempotency_key,
                 lambda: {"recordings": [r.request() for r in recordings]},
                 DemonstrationBatchRecorded,
                 lambda: DemonstrationBatchRecorded(recorded=record_batch(
                     session=session, cache=cache, recordings=recordings, identity=identity)))


def _once(
    session: Session, idempotency_key: str | None, request: Callable[[], dict[str, object]],
    answer_type: type[Answer], run: Callable[[], Answer],
) -> tuple[Answer, bool]:
    """`run()`, unless the key was answered already.

    Then that answer (and True). The submission as the key's hash covers it, `request()`, is
    built only when there is a key.
    """
    if idempotency_key is not None:
        stored = idempotency.reserve(session, idempotency_key,
                                     idempotency.request_hash(request()))
        if stored is not None:
            return answer_type.model_validate_json(stored.response), True
    answer = run()
    if idempotency_key is not None:
        idempotency.store(session, idempotency_key, 201, answer.model_dump(mode="json"))
    return answer, False
