"""Shared fixtures: a migrated, seeded lab database per test and an API client on it.

Set INHAND_TEST_DATABASE_URL to run the suite against PostgreSQL instead of a SQLite file.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.db.engine import get_engine, session_scope
from app.main import create_app
from app.services.auth import create_token
from app.services.setup import prepare_database

POSTGRES_URL = os.environ.get("INHAND_TEST_DATABASE_URL")
#: The pytest-xdist group of the browser tests (`--dist loadgroup`, as `make test` runs).
BROWSER_GROUP = "browser"


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Drop the session's PostgreSQL databases before pytest-xdist may end this worker."""
    if POSTGRES_URL:
        from tests.postgres import finish

        finish()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The browser tests share one `inhand serve` and one chromium (tests/e2e/conftest.py):
    under pytest-xdist they all run in one worker, beside the others."""
    for item in items:
        if item.get_closest_marker("e2e") is not None:
            item.add_marker(pytest.mark.xdist_group(BROWSER_GROUP))


@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A SQLite database migrated and seeded once; tests get copies."""
    path = tmp_path_factory.mktemp("template") / "lab.db"
    url = f"sqlite:///{path}"
    prepare_database(url)
    get_engine(url).dispose()  # the last connection to close checkpoints the WAL into the file
    return path


@pytest.fixture
def database_url(tmp_path: Path, sqlite_template: Path) -> Iterator[str]:
    """A fresh lab database at its seeded state."""
    if POSTGRES_URL:
        from tests.postgres import fresh_postgres_lab

        yield from fresh_postgres_lab(POSTGRES_URL)
        return
    path = tmp_path / "lab.db"
    shutil.copyfile(sqlite_template, path)
    yield f"sqlite:///{path}"


@pytest.fixture
def settings(database_url: str) -> Settings:
    return Settings(database_url=database_url, viewer_port=0)


def make_token(database_url: str, role: str, name: str | None = None) -> str:
    """A new API token of `role` in the lab at `database_url`."""
    with session_scope(database_url, write=True) as session:
        return create_token(session, name=name or f"test-{role}", role=role).token


@pytest.fixture
def admin_token(database_url: str) -> str:
    return make_token(database_url, "admin")


@pytest.fixture
def operator_token(database_url: str) -> str:
    return make_token(database_url, "operator")


@pytest.fixture
def anonymous_client(settings: Settings) -> Iterator[TestClient]:
    """An API client without a token (lifespan run, so the database is at head)."""
    with TestClient(create_app(settings)) as test_client:
        yield test_client


@pytest.fixture
def client(anonymous_client: TestClient, admin_token: str) -> TestClient:
    """An API client acting with an admin token."""
    anonymous_client.headers["Authorization"] = f"Bearer {admin_token}"
    return anonymous_client
