"""The expert transition classes: listing them and overriding single cells (III-A.1)."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.tables import TransitionOverrideRow
from app.model.taxonomy import CLASS_OF_CODE, TransitionClass
from app.services.auth import Identity, log_write
from app.services.errors import InvalidInput
from app.services.lab_state import ALL_OBJECTS, LabCache, LabSnapshot, bump_revision


@dataclass(frozen=True, slots=True)
class Transition:
    """One ordered pair of distinct grasps for one object: class, p, whether overridden and
    the rule that decided the class (taxonomy.object_classes)."""

    object: str
    from_grasp: int
    to_grasp: int
    transition_class: str
    p: float
    overridden: bool
    rule: str


def listing(snapshot: LabSnapshot, *, object_id: str | None = None) -> list[Transition]:
    """Every ordered pair of distinct grasps, per object (or for one object)."""
    catalog = snapshot.catalog
    objects = (
        range(len(catalog.objects))
        if object_id is None
        else [catalog.object_index(object_id, ("query", "object"))]
    )
    n_grasps = len(catalog.grasps)
    pairs = [(i, j) for i in range(n_grasps) for j in range(n_grasps) if i != j]
    success = snapshot.model.success
    return [
        Transition(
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
) -> TransitionOverrideRow:
    """Set the expert class of one transition (for one object, or all); counts stay, the prior
    is rebuilt on the next read."""
    snapshot = cache.current()
    catalog = snapshot.catalog
    catalog.grasp_index(from_grasp, ("path", "from_grasp"))
    catalog.grasp_index(to_grasp, ("path", "to_grasp"))
    if from_grasp == to_grasp:
        raise InvalidInput(
            "from and to must differ: holding a grasp always succeeds (eq. 8)", ("path", "to_grasp")
        )
    scope = ALL_OBJECTS
    if object_id is not None:
        catalog.object_index(object_id, ("body", "object"))
        scope = object_id
    try:
        cls = TransitionClass(transition_class)
    except ValueError:
        allowed = ", ".join(c.value for c in TransitionClass)
        raise InvalidInput(
            f"unknown class {transition_class!r}; allowed: {allowed}", ("body", "transition_class")
        ) from None
    bump_revision(session)
    row = session.scalar(
        select(TransitionOverrideRow).where(
            TransitionOverrideRow.scope == scope,
            TransitionOverrideRow.from_grasp == from_grasp,
            TransitionOverrideRow.to_grasp == to_grasp,
        )
    )
    if row is None:
        row = TransitionOverrideRow(scope=scope, from_grasp=from_grasp, to_grasp=to_grasp)
        session.add(row)
    row.transition_class = cls.value
    row.reason = reason.strip()
    row.created_at = datetime.now(UTC)
    log_write(
        session, identity, "transition.override", f"{scope} {from_grasp}->{to_grasp} {cls.value}"
    )
    session.flush()
    return row
