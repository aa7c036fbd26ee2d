"""Bringing a database to a usable state.

Migrations to head, then the seed data once; and adopting a newer seed's facts in a lab that was
seeded with older ones (`reseed`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from app.db.engine import session_scope
from app.db.migrate import upgrade
from app.db.repository import Hyperparameters, bump_revision, read_revision
from app.db.tables import (
    ALL_OBJECTS,
    Base,
    GraspRow,
    HyperparametersRow,
    InfeasibleGraspRow,
    ObjectPartRow,
    ObjectRow,
    PartAdjacencyRow,
    TransitionClassRow,
    TransitionOverrideRow,
    WriteLogRow,
)
from app.errors import Conflict
from app.seed import CHANGE_SEPARATOR, GRASP_SEPARATOR, MOVEMENT_SEPARATOR, SeedData, load_seed
from app.services.auth import log_write
from app.services.transitions import OVERRIDE_ACTION

#: The tables that hold the seed's facts, replaced whole by `reseed` (grasps and objects are
#: updated in place: demonstrations, counts and executions refer to them).
FACT_TABLES: tuple[type[Base], ...] = (GraspRow, ObjectRow, InfeasibleGraspRow, ObjectPartRow,
                                       PartAdjacencyRow, TransitionClassRow)


def fact_rows(data: SeedData) -> dict[type[Base], list[dict[str, Any]]]:
    """The rows of each fact table for the seed facts, as column values."""
    return {
        GraspRow: [
            {"id": g.id, "name": g.name, "category": g.category, "opposition": g.opposition,
             "thumb": g.thumb, "virtual_fingers": g.virtual_fingers,
             "object_shape": g.object_shape, "aperture": g.aperture,
             "palm_contact": g.palm_contact, "finger_posture": g.finger_posture,
             "thumb_contact": g.thumb_contact}
            for g in data.grasps],
        ObjectRow: [
            {"id": o.id, "position": k, "name": o.name, "shape": o.shape, "size": o.size,
             "rationale": o.rationale}
            for k, o in enumerate(data.objects)],
        InfeasibleGraspRow: [
            {"object_id": o.id, "grasp_id": g}
            for o in data.objects for g in sorted(o.infeasible_grasps)],
        ObjectPartRow: [
            {"object_id": o.id, "part": part.name, "grasp_id": g}
            for o in data.objects for part in o.parts for g in sorted(part.grasps)],
        PartAdjacencyRow: [
            {"object_id": o.id, "part": part.name, "adjacent_part": other}
            for o in data.objects for part in o.parts for other in sorted(part.adjacent)],
        TransitionClassRow: [
            {"from_grasp": a, "to_grasp": b, "transition_class": r.transition_class.value,
             "movements": MOVEMENT_SEPARATOR.join(m.value for m in r.movements),
             "changes": CHANGE_SEPARATOR.join(r.changes),
             "rule": r.rule, "intermediates": GRASP_SEPARATOR.join(str(g) for g in r.intermediates)}
            for (a, b), r in sorted(data.derived.items())],
    }


def _seed_overrides(data: SeedData, now: datetime) -> list[TransitionOverrideRow]:
    """The seed's all-object overrides (transition_overrides.csv) as rows."""
    return [TransitionOverrideRow(scope=ALL_OBJECTS, from_grasp=o.source, to_grasp=o.target,
                                  transition_class=o.transition_class.value, reason=o.reason,
                                  created_at=now)
            for o in data.overrides]


def seed(session: Session, data: SeedData) -> None:
    """Write the reviewed seed facts and default hyperparameters into an empty database."""
    for table, rows in fact_rows(data).items():
        session.add_all(table(**row) for row in rows)
        session.flush()  # grasps and objects before the rows that refer to them
    session.add_all(_seed_overrides(data, datetime.now(UTC)))
    session.add(HyperparametersRow(id=1, revision=0,
                                   **Hyperparameters.paper_defaults().model_dump()))


def prepare_database(database_url: str, seed_dir: Path | None = None) -> bool:
    """Migrate to head and seed an empty database; return whether it was seeded now."""
    upgrade(database_url)
    with session_scope(database_url, write=True) as session:
        if session.scalar(select(HyperparametersRow.id)) is not None:
            return False
        seed(session, load_seed(seed_dir) if seed_dir else load_seed())
        return True


def differences_from_shipped(database_url: str, seed_dir: Path | None = None) -> list[str]:
    """The fact tables of the lab at database_url that differ from the seed in seed_dir.

    seed_dir defaults to the shipped seed_data/; the tables as `fact_differences` names them.
    """
    data = load_seed(seed_dir) if seed_dir else load_seed()
    with session_scope(database_url, snapshot=True) as session:
        return fact_differences(session, data)


def _row_set(rows: Iterable[Mapping[str, Any]]) -> set[tuple[tuple[str, Any], ...]]:
    """Rows as a set of (column, value) tuples, to compare tables whatever their order."""
    return {tuple(sorted(row.items())) for row in rows}


def _stored_rows(session: Session, table: type[Base]) -> set[tuple[tuple[str, Any], ...]]:
    """Every row of a fact table, as `_row_set` gives it."""
    return _row_set(session.execute(select(*table.__table__.columns)).mappings())


def _lab_overrides(session: Session) -> set[tuple[int, int]]:
    """The (from, to) of every all-object override an admin set (it has a write-log entry).

    The other all-object overrides came with the seed.
    """
    targets = session.scalars(select(WriteLogRow.target).where(
        WriteLogRow.action == OVERRIDE_ACTION, WriteLogRow.target.startswith(f"{ALL_OBJECTS} ")))
    pairs = set()
    for target in targets:
        source, _, rest = target.removeprefix(f"{ALL_OBJECTS} ").partition("->")
        pairs.add((int(source), int(rest.split()[0])))
    return pairs


def _seeded_overrides(session: Session) -> list[TransitionOverrideRow]:
    """The stored all-object overrides that came with a seed, not from an admin."""
    lab = _lab_overrides(session)
    return [row for row in session.scalars(select(TransitionOverrideRow).where(
        TransitionOverrideRow.scope == ALL_OBJECTS)) if (row.from_grasp, row.to_grasp) not in lab]


def _override_facts(rows: list[TransitionOverrideRow] | list[Any]) -> set[tuple[Any, ...]]:
    return {(r.from_grasp, r.to_grasp, r.transition_class, r.reason) for r in rows}


def fact_differences(session: Session, data: SeedData) -> list[str]:
    """The fact tables whose stored rows differ from the seed facts in `data`; [] when shipped.

    And `transition_overrides` for the seed's own overrides; [] when the lab has the shipped facts.
    """
    shipped = fact_rows(data)
    differing = [table.__tablename__ for table in FACT_TABLES
                 if _stored_rows(session, table) != _row_set(shipped[table])]
    if _override_facts(_seeded_overrides(session)) != _override_facts(
            _seed_overrides(data, datetime.now(UTC))):
        differing.append(TransitionOverrideRow.__tablename__)
    return differing


@dataclass(frozen=True, slots=True)
class ReseedResult:
    """What `reseed` replaced, wrote and kept, and the lab's new revision.

    The tables that differed, the rows written per fact table, the admins' overrides kept.
    """

    changed: list[str]
    rows: dict[str, int]
    kept_overrides: int
    revision: int


def reseed(session: Session, data: SeedData) -> ReseedResult:
    """Replace the lab's seed facts by those in `data`, in the session's transaction.

    Grasps, objects, infeasible grasps, parts, derived classes and the seed's own all-object
    overrides. Demonstrations, counts, executions, settings, tokens, claims and every override an
    admin set stay; the revision is bumped so that every worker rebuilds its model.
    """
    changed = fact_differences(session, data)
    if not changed:
        return ReseedResult(changed=[], rows={}, kept_overrides=0,
                            revision=read_revision(session))
    missing = [str(g) for g in sorted(set(session.scalars(select(GraspRow.id)))
                                      - {g.id for g in data.grasps})]
    missing += sorted(set(session.scalars(select(ObjectRow.id))) - {o.id for o in data.objects})
    if missing:
        raise Conflict(f"the lab has grasps or objects the seed lacks ({', '.join(missing)}): "
                       "their records would lose their meaning, so nothing was changed",
                       ("seed_dir",))
    revision = bump_revision(session)
    rows = fact_rows(data)
    for table in (InfeasibleGraspRow, ObjectPartRow, TransitionClassRow):
        session.execute(delete(table))
    session.flush()
    for row in session.scalars(select(ObjectRow)):
        row.position = -1 - row.position  # free the positions (unique) for the new order
    session.flush()
    for table in (GraspRow, ObjectRow):
        for values in rows[table]:
            session.merge(table(**values))
        session.flush()
    for table in (InfeasibleGraspRow, ObjectPartRow, TransitionClassRow):
        session.add_all(table(**values) for values in rows[table])
    for row in _seeded_overrides(session):
        session.delete(row)
    session.flush()
    kept = {(r.from_grasp, r.to_grasp) for r in session.scalars(
        select(TransitionOverrideRow).where(TransitionOverrideRow.scope == ALL_OBJECTS))}
    session.add_all(row for row in _seed_overrides(data, datetime.now(UTC))
                    if (row.from_grasp, row.to_grasp) not in kept)
    log_write(session, None, "db.reseed", ", ".join(changed))
    session.flush()
    return ReseedResult(changed=changed,
                        rows={table.__tablename__: len(rows[table]) for table in FACT_TABLES},
                        kept_overrides=len(kept), revision=revision)
