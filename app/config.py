"""Settings of a running lab, read from INHAND_* environment variables or an optional .env."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic_settings import BaseSettings, SettingsConfigDict

#: The repository root: seed_data/, migrations/ and static/ live beside the app package.
PROJECT_ROOT = Path(__file__).resolve().parent.parent


class Settings(BaseSettings):
    """Where the lab's data live and how the service listens."""

    model_config = SettingsConfigDict(env_prefix="INHAND_", env_file=".env", extra="ignore")

    database_url: str = "sqlite:///inhand.db"
    host: str = "127.0.0.1"
    port: int = 8000
    viewer_port: int = 8080
    seed_dir: Path = PROJECT_ROOT / "seed_data"
    static_dir: Path = PROJECT_ROOT / "static"
    migrations_dir: Path = PROJECT_ROOT / "migrations"


@lru_cache
def get_settings() -> Settings:
    """The process's settings, read once."""
    return Settings()
