"""Alembic: upgrade head on an empty database, downgrade to base, upgrade again; no drift."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import create_engine, inspect, text

from app.db.migrate import alembic_config, downgrade, upgrade
from app.db.tables import Base
from app.seed import load_seed


def test_round_trip_and_no_drift(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'round.db'}"
    upgrade(url)
    engine = create_engine(url)
    assert set(Base.metadata.tables) <= set(inspect(engine).get_table_names())
    downgrade(url, "base")
    assert set(inspect(engine).get_table_names()) <= {"alembic_version"}
    upgrade(url)
    with engine.connect() as connection:
        drift = compare_metadata(MigrationContext.configure(connection), Base.metadata)
    assert drift == []
    command.check(alembic_config(url))  # raises if autogenerate would emit anything
    engine.dispose()


def test_an_existing_lab_gets_the_grasp_attributes_of_grasps_csv(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'old.db'}"
    upgrade(url, "36d13b9daea4")  # the schema before grasp attributes and object parts
    engine = create_engine(url)
    grasps = load_seed().grasps
    with engine.begin() as connection:
        connection.execute(text(
            "INSERT INTO grasps (id, name, category, opposition, thumb, virtual_fingers) "
            "VALUES (:id, :name, :category, :opposition, :thumb, :virtual_fingers)"),
            [{"id": g.id, "name": g.name, "category": g.category, "opposition": g.opposition,
              "thumb": g.thumb, "virtual_fingers": g.virtual_fingers} for g in grasps])
    upgrade(url)
    with engine.connect() as connection:
        stored = connection.execute(text(
            "SELECT id, object_shape, aperture, palm_contact FROM grasps ORDER BY id")).all()
    engine.dispose()
    assert [tuple(row) for row in stored] == [
        (g.id, g.object_shape, g.aperture, g.palm_contact) for g in grasps]
