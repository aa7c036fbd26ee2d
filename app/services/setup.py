"""Bringing a database to a usable state: migrations to head, then the seed data once."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.engine import session_scope
from app.db.migrate import upgrade
from app.db.tables import (
    Base,
    GraspRow,
    HyperparametersRow,
    InfeasibleGraspRow,
    ObjectPartRow,
    ObjectRow,
    TransitionClassRow,
    TransitionOverrideRow,
)
from app.model.mdp import DEFAULT_HORIZON
from app.model.policy import DEFAULT_PRIOR_STRENGTH
from app.seed import GRASP_SEPARATOR, MOVEMENT_SEPARATOR, SeedData, load_seed
from app.services.lab_state import ALL_OBJECTS

#: The paper's class probabilities (III-A.1).
DEFAULT_CLASS_PROBABILITIES = {"easy": 0.8, "complex": 0.2, "impossible": 0.0}


def fact_rows(data: SeedData) -> dict[type[Base], list[dict[str, Any]]]:
    """The rows of each fact table for the seed facts, as column values."""
    return {
        GraspRow: [
            {"id": g.id, "name": g.name, "category": g.category, "opposition": g.opposition,
             "thumb": g.thumb, "virtual_fingers": g.virtual_fingers,
             "object_shape": g.object_shape, "aperture": g.aperture,
             "palm_contact": g.palm_contact}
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
        TransitionClassRow: [
            {"from_grasp": a, "to_grasp": b, "transition_class": r.transition_class.value,
             "movements": MOVEMENT_SEPARATOR.join(m.value for m in r.movements),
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
    session.add(
        HyperparametersRow(
            id=1,
            horizon=DEFAULT_HORIZON,
            p_easy=DEFAULT_CLASS_PROBABILITIES["easy"],
            p_complex=DEFAULT_CLASS_PROBABILITIES["complex"],
            p_impossible=DEFAULT_CLASS_PROBABILITIES["impossible"],
            prior_strength=DEFAULT_PRIOR_STRENGTH,
            revision=0,
        )
    )


def prepare_database(database_url: str, seed_dir: Path | None = None) -> bool:
    """Migrate to head and seed an empty database; return whether it was seeded now."""
    upgrade(database_url)
    with session_scope(database_url, write=True) as session:
        if session.scalar(select(HyperparametersRow.id)) is not None:
            return False
        seed(session, load_seed(seed_dir) if seed_dir else load_seed())
        return True
