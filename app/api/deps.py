"""Dependencies as types: settings, the lab cache and snapshot, read and write sessions."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.engine import session_scope
from app.services.lab_state import LabCache, LabSnapshot, lab_cache


def get_settings_dep(request: Request) -> Settings:
    """The settings the app was created with."""
    return request.app.state.settings


SettingsDep = Annotated[Settings, Depends(get_settings_dep)]


def get_cache(settings: SettingsDep) -> LabCache:
    """The process's model cache for the app's database."""
    return lab_cache(settings.database_url)


CacheDep = Annotated[LabCache, Depends(get_cache)]


def get_snapshot(cache: CacheDep) -> LabSnapshot:
    """The model as of the last committed write."""
    return cache.current()


SnapshotDep = Annotated[LabSnapshot, Depends(get_snapshot)]


def get_read_session(settings: SettingsDep) -> Iterator[Session]:
    """A consistent read-only view of the database for one request."""
    with session_scope(settings.database_url, snapshot=True) as session:
        yield session


def get_write_session(settings: SettingsDep) -> Iterator[Session]:
    """One transaction per request, committed before the response is sent (so an answer
    always means the write is durable) or rolled back on any error."""
    with session_scope(settings.database_url, write=True) as session:
        yield session


ReadSessionDep = Annotated[Session, Depends(get_read_session)]
WriteSessionDep = Annotated[Session, Depends(get_write_session, scope="function")]
