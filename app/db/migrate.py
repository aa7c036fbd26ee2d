"""Bring a database to the head of the Alembic migrations in migrations/."""

from __future__ import annotations

from alembic import command
from alembic.config import Config

from app.config import get_settings
from app.db.engine import normalize_url


def alembic_config(url: str) -> Config:
    """An Alembic config for the project's migrations and this database URL."""
    config = Config()
    config.set_main_option("script_location", str(get_settings().migrations_dir))
    config.set_main_option("sqlalchemy.url", normalize_url(url).replace("%", "%%"))
    return config


def upgrade(url: str, revision: str = "head") -> None:
    """Migrate the database at `url` up to `revision`."""
    command.upgrade(alembic_config(url), revision)


def downgrade(url: str, revision: str = "base") -> None:
    """Migrate the database at `url` down to `revision`."""
    command.downgrade(alembic_config(url), revision)
