"""The expert transition classes: listing them and overriding single cells (III-A.1)."""

from __future__ import annotations

from datetime import UTC, datetime

from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.repository import bump_revision
from app.db.tables import (
    ALL_OBJECTS,
    DemonstrationRow,
    TransitionOverrideEventRow,
    TransitionOverrideRow,
)
from app.errors import InvalidInput, NotFound
from app.model.learning import novel_moves
from app.model.taxonomy import CLASS_OF_CODE, TransitionClass
from app.services.auth import Identity, log_write
from app.services.lab.cache import LabCache
from app.services.lab.catalog import Catalog
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_TEXT_LENGTH, clean_text
from app.services.recording.demonstrations import parse_sequence

#: The write-log action of an override (services/setup.py tells an admin's overrides from the
#: seed's by it).
OVERRIDE_ACTION = "transition.override"
#: The write-log action of undoing an override (the rule decides the cell again).
UNDO_ACTION = "transition.override.undo"


class TransitionPublic(BaseModel):
    """One ordered pair of distinct grasps for one object.

    Class, p, whether overridden and the rule that decided the class
    (transition_rules.object_classes).
    """

    object: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    transition_class: str = Field(serialization_alias="class")
    p: float
    overridden: bool
    rule: str = Field(description="the rule or override that decided the class "
                                  "(app/model/transition_rules.py)")


class TransitionOverridePublic(BaseModel):
    """An expert override: its scope (an object id, or '*' for every object) and class."""

    model_config = ConfigDict(from_attributes=True)

    scope: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    transition_class: str = Field(serialization_alias="class")
    reason: str


def list_transitions(
    snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[TransitionPublic]:
    """Every ordered pair of distinct grasps, per object (or for one object)."""
    catalog = snapshot.catalog
    objects = (
        range(len(catalog.objects))
        if object_id is None
        else [catalog.index_of_object(object_id, ("query", "object"))]
    )
    n_grasps = len(catalog.grasps)
    pairs = [(i, j) for i in range(n_grasps) for j in range(n_grasps) if i != j]
    success = snapshot.model.success
    return [
        TransitionPublic(
            object=catalog.objects[m].id,
            from_grasp=catalog.grasps[i].id,
            to_grasp=catalog.grasps[j].id,
            transition_class=CLASS_OF_CODE[int(snapshot.class_codes[m, i, j])].value,
            p=float(success[m, i, j]),
            overridden=bool(snapshot.overridden[m, i, j]),
            rule=snapshot.classes.rule_names[snapshot.classes.rule[m, i, j]],
        )
        for m in objects
        for i, j in pairs
    ]


def checked_cell(
    catalog: Catalog, from_grasp: int, to_grasp: int, object_id: str | None,
    object_location: tuple[str, ...] = ("body", "object"),
) -> str:
    """The override scope (object id, or ALL_OBJECTS) of a valid cell.

    InvalidInput naming the bad part otherwise.
    """
    catalog.index_of_grasp(from_grasp, ("path", "from_grasp"))
    catalog.index_of_grasp(to_grasp, ("path", "to_grasp"))
    if from_grasp == to_grasp:
        raise InvalidInput(
            "from and to must differ: holding a grasp always succeeds (eq. 8)", ("path", "to_grasp")
        )
    if object_id is None:
        return ALL_OBJECTS
    catalog.index_of_object(object_id, object_location)
    return object_id


def checked_class(transition_class: str, location: tuple[str, ...]) -> TransitionClass:
    """The TransitionClass of a name; InvalidInput listing the allowed ones otherwise."""
    try:
        return TransitionClass(transition_class)
    except ValueError:
        allowed = ", ".join(c.value for c in TransitionClass)
        raise InvalidInput(
            f"unknown class {transition_class!r}; allowed: {allowed}", location) from None


def _stored_override(
    session: Session, scope: str, from_grasp: int, to_grasp: int
) -> TransitionOverrideRow | None:
    return session.scalar(select(TransitionOverrideRow).where(
        TransitionOverrideRow.scope == scope, TransitionOverrideRow.from_grasp == from_grasp,
        TransitionOverrideRow.to_grasp == to_grasp))


def _log_event(
    session: Session, identity: Identity | None, *, scope: str, from_grasp: int, to_grasp: int,
    change: str, before: str | None, after: str | None, reason: str,
) -> None:
    """Keep the change in the override audit (it outlives an undone override's row)."""
    session.add(TransitionOverrideEventRow(
        created_at=datetime.now(UTC), token_id=identity.token_id if identity else None,
        scope=scope, from_grasp=from_grasp, to_grasp=to_grasp, change=change,
        class_before=before, class_after=after, reason=reason))


def set_override(
    *,
    session: Session,
    cache: LabCache,
    from_grasp: int,
    to_grasp: int,
    transition_class: str,
    object_id: str | None = None,
    reason: str = "",
    identity: Identity | None = None,
) -> TransitionOverridePublic:
    """Set the expert class of one transition (for one object, or all).

    Counts stay, the prior is rebuilt on the next read.
    """
    scope = checked_cell(cache.current().catalog, from_grasp, to_grasp, object_id)
    cls = checked_class(transition_class, ("body", "transition_class"))
    reason = clean_text(reason, "reason", limit=MAX_TEXT_LENGTH)
    bump_revision(session)
    row = _stored_override(session, scope, from_grasp, to_grasp)
    before = None if row is None else row.transition_class
    if row is None:
        row = TransitionOverrideRow(scope=scope, from_grasp=from_grasp, to_grasp=to_grasp)
        session.add(row)
    row.transition_class = cls.value
    row.reason = reason
    row.created_at = datetime.now(UTC)
    log_write(session, identity, OVERRIDE_ACTION, f"{scope} {from_grasp}->{to_grasp} {cls.value}")
    _log_event(session, identity, scope=scope, from_grasp=from_grasp, to_grasp=to_grasp,
               change="set", before=before, after=cls.value, reason=reason)
    session.flush()
    return TransitionOverridePublic.model_validate(row)


def remove_override(
    *,
    session: Session,
    cache: LabCache,
    from_grasp: int,
    to_grasp: int,
    object_id: str | None = None,
    reason: str = "",
    identity: Identity | None = None,
) -> TransitionOverridePublic:
    """Undo the override of one transition (for one object, or the all-object one).

    The rules decide the cell again; the removed override is returned and kept in the audit.
    """
    scope = checked_cell(cache.current().catalog, from_grasp, to_grasp, object_id,
                         ("query", "object"))
    reason = clean_text(reason, "reason", limit=MAX_TEXT_LENGTH)
    bump_revision(session)
    row = _stored_override(session, scope, from_grasp, to_grasp)
    if row is None:
        where = "every object" if scope == ALL_OBJECTS else f"the {scope}"
        raise NotFound(f"no override of {from_grasp} -> {to_grasp} for {where}",
                       ("path", "to_grasp"))
    removed = TransitionOverridePublic.model_validate(row)
    session.delete(row)
    log_write(session, identity, UNDO_ACTION, f"{scope} {from_grasp}->{to_grasp}")
    _log_event(session, identity, scope=scope, from_grasp=from_grasp, to_grasp=to_grasp,
               change="undo", before=removed.transition_class, after=None, reason=reason)
    session.flush()
    return removed


class NovelTransitionPublic(BaseModel):
    """A transition subjects demonstrated that the lab's classes give p = 0 (a novel move).

    How often, by whom, when last, the class and rule that make it impossible, and the p the
    demonstrations give it (`model.inference`). Plans of the expert's and the learned policy
    never take it, policy=inferred's may; the expert reviews it and may give the cell a class
    (an override).
    """

    object: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    demonstrations: int = Field(description="standing demonstrations that make this move")
    subjects: list[str]
    last_seen_at: datetime
    transition_class: str = Field(serialization_alias="class")
    rule: str
    p_inferred: float = Field(description="p inferred from the demonstrations (q ~ Q*(p), "
                                          "GET /transitions/inferred)")
    p_low: float = Field(description="lower bound of p_inferred's 95 % interval")
    p_high: float = Field(description="upper bound of p_inferred's 95 % interval")


def novel_transitions(
    session: Session, snapshot: LabSnapshot, *, object_id: str | None = None
) -> list[NovelTransitionPublic]:
    """The novel transitions of the standing demonstrations, most demonstrated first.

    Of one object, or all: the Expert page's review queue.
    """
    catalog = snapshot.catalog
    objects = {o.id: m for m, o in enumerate(catalog.objects)}
    if object_id is not None:
        catalog.index_of_object(object_id, ("query", "object"))
    query = select(DemonstrationRow).where(DemonstrationRow.retracted_at.is_(None))
    if object_id is not None:
        query = query.where(DemonstrationRow.object_id == object_id)
    seen: dict[tuple[str, int, int], list[DemonstrationRow]] = {}
    for row in session.scalars(query.order_by(DemonstrationRow.id)):
        indices = [catalog.index_of_grasp(g, ()) for g in parse_sequence(row.sequence)]
        for i, j in novel_moves(snapshot.model.success, objects[row.object_id], indices):
            seen.setdefault((row.object_id, i, j), []).append(row)
    names = snapshot.classes.rule_names
    inference = snapshot.success_inference() if seen else None
    low, high = inference.interval() if inference is not None else (None, None)
    found = []
    for (object_key, i, j), rows in seen.items():
        cell = objects[object_key], i, j
        found.append(NovelTransitionPublic(
            object=object_key, from_grasp=catalog.grasps[i].id, to_grasp=catalog.grasps[j].id,
            demonstrations=len({r.id for r in rows}), subjects=sorted({r.subject for r in rows}),
            last_seen_at=max(r.created_at for r in rows),
            transition_class=CLASS_OF_CODE[int(snapshot.class_codes[cell])].value,
            rule=names[snapshot.classes.rule[cell]],
            p_inferred=float(inference.p[cell]), p_low=float(low[cell]),
            p_high=float(high[cell])))
    return sorted(found, key=lambda n: (-n.demonstrations, n.object, n.from_grasp, n.to_grasp))
