"""Settings of a running lab, read from INHAND_* environment variables or an optional .env."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from app.model.active.stopping import DEFAULT_STOP_THRESHOLD
from app.model.active.strategies import PAPER_BATCH
from app.resources import MIGRATIONS_DIR, SEED_DIR, STATIC_DIR


class Settings(BaseSettings):
    """Where the lab's data live and how the service listens."""

    model_config = SettingsConfigDict(env_prefix="INHAND_", env_file=".env", extra="ignore")

    database_url: str = "sqlite:///inhand.db"
    host: str = "127.0.0.1"
    port: int = 8000
    viewer_port: int = 8080
    seed_dir: Path = SEED_DIR
    static_dir: Path = STATIC_DIR
    migrations_dir: Path = MIGRATIONS_DIR
    #: Rendered grasp thumbnails (rendered again whenever the hand model changes).
    cache_dir: Path = Path.home() / ".cache" / "inhand"
    #: Planning, queries, catalog and policy exports: open to anyone who can reach the service
    #: ("open", the default on a lab network) or to token holders only ("token"). The
    #: demonstration log names subjects and always needs a token; writes need a role.
    read_access: Literal["open", "token"] = "open"
    #: Origins allowed to call the API from other web pages; empty = CORS off.
    cors_origins: list[str] = []
    #: Largest request body accepted (bytes); larger ones get 413 before they are read.
    max_body_bytes: int = 1_000_000
    #: The same for data-glove streams (recognitions, calibrations): 8 MB is about 2 minutes
    #: of a 22-channel glove at 120 Hz written at full float precision.
    max_stream_bytes: int = 8_000_000
    #: The lab's glove mapping (TOML, see app/services/glove/mapping.py); None: streams name
    #: the hand model's joints, in radians.
    glove_mapping: Path | None = None
    #: Default lease of a claimed query (seconds).
    claim_seconds: int = 600
    #: Expected plan changes of the most promising next recording below which GET /progress
    #: advises to stop recording an object (app.model.active.stopping). Advice only (the model does
    #: not depend on it), so a setting per process; a request may ask with its own ?threshold=.
    stop_threshold: float = DEFAULT_STOP_THRESHOLD
    #: Recordings a subject should give in one session, shown on the Record page against what
    #: this browser session recorded (advice only). The paper recorded each of its 5 subjects
    #: on the 20 parent sets of highest entropy (IV).
    session_target: int = Field(default=PAPER_BATCH, ge=1, le=10_000)


@lru_cache
def get_settings() -> Settings:
    """The process's settings, read once."""
    return Settings()
