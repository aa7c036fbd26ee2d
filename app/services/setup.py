"""Bringing a database to a usable state: migrations to head, then the seed data once."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.engine import session_scope
from app.db.migrate import upgrade
from app.db.repository import Hyperparameters
from app.db.tables import (
    ALL_OBJECTS,
    GraspRow,
    HyperparametersRow,
    InfeasibleGraspRow,
    ObjectRow,
    TransitionClassRow,
    TransitionOverrideRow,
)
from app.seed import MOVEMENT_SEPARATOR, SeedData, load_seed


def seed(session: Session, data: SeedData) -> None:
    """Write the reviewed seed facts and default hyperparameters into an empty database."""
    session.add_all(
        GraspRow(
            id=g.id,
            name=g.name,
            category=g.category,
            opposition=g.opposition,
            thumb=g.thumb,
            virtual_fingers=g.virtual_fingers,
        )
        for g in data.grasps
    )
    session.add_all(
        ObjectRow(
            id=o.id, position=k, name=o.name, shape=o.shape, size=o.size, rationale=o.rationale
        )
        for k, o in enumerate(data.objects)
    )
    session.flush()
    session.add_all(
        InfeasibleGraspRow(object_id=o.id, grasp_id=g)
        for o in data.objects
        for g in sorted(o.infeasible_grasps)
    )
    session.add_all(
        TransitionClassRow(
            from_grasp=a,
            to_grasp=b,
            transition_class=r.transition_class.value,
            movements=MOVEMENT_SEPARATOR.join(m.value for m in r.movements),
            rule=r.rule,
        )
        for (a, b), r in sorted(data.derived.items())
    )
    now = datetime.now(UTC)
    session.add_all(
        TransitionOverrideRow(
            scope=ALL_OBJECTS,
            from_grasp=o.source,
            to_grasp=o.target,
            transition_class=o.transition_class.value,
            reason=o.reason,
            created_at=now,
        )
        for o in data.overrides
    )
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
