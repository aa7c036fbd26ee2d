"""Dependencies as types: settings, the lab cache and snapshot, read and write sessions."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from typing import Annotated, TypeVar

from fastapi import Depends, Query, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.api.schemas import Moment, ObjectFilter, QueryBool, SubjectFilter, SubjectPrefixFilter
from app.config import Settings
from app.db.engine import get_engine, session_scope
from app.services.auth import Identity, authenticate, missing_token, require_role
from app.services.lab.cache import LabCache, lab_cache
from app.services.lab.state import LabSnapshot
from app.services.recording.demonstrations import DemonstrationFilter

Answer = TypeVar("Answer")
#: The roles that may record and retract demonstrations and claim queries.
OPERATOR_ROLES = ("operator", "admin")


async def get_settings_dep(request: Request) -> Settings:
    """The settings the app was created with."""
    return request.app.state.settings


SettingsDep = Annotated[Settings, Depends(get_settings_dep)]


def utc_now() -> datetime:
    """The time now, in UTC."""
    return datetime.now(UTC)


async def get_clock() -> Callable[[], datetime]:
    """The clock that times leases: the system's.

    A test overrides this dependency to move time on without waiting for it.
    """
    return utc_now


ClockDep = Annotated[Callable[[], datetime], Depends(get_clock)]


async def get_cache(settings: SettingsDep) -> LabCache:
    """The process's model cache for the app's database."""
    return lab_cache(settings.database_url)


CacheDep = Annotated[LabCache, Depends(get_cache)]


async def get_snapshot(cache: CacheDep) -> LabSnapshot:
    """The model as of the last committed write.

    Checked on the event loop (microseconds), rebuilt in the thread pool when another writer
    moved it.
    """
    snapshot = cache.fresh()
    return snapshot if snapshot is not None else await run_in_threadpool(cache.current)


SnapshotDep = Annotated[LabSnapshot, Depends(get_snapshot)]


def known_object_filter(snapshot: SnapshotDep, object: ObjectFilter = None) -> str | None:
    """The `object` query filter of a listing, checked against the catalog.

    An unknown id is a 422 naming the allowed ones, not an empty list.
    """
    if object is not None:
        snapshot.catalog.index_of_object(object, ("query", "object"))
    return object


KnownObjectFilter = Annotated[str | None, Depends(known_object_filter)]


def demonstration_filter(
    object: KnownObjectFilter,
    subject: SubjectFilter = None,
    subject_prefix: SubjectPrefixFilter = None,
    include_retracted: QueryBool = True,
    created_from: Annotated[Moment | None, Query(
        description="only those created at or after this time (ISO 8601; naive = UTC)")] = None,
    created_before: Annotated[Moment | None, Query(
        description="only those created before this time (ISO 8601; naive = UTC)")] = None,
) -> DemonstrationFilter:
    """The query filters of the demonstration log, shared by its listing and its CSV export."""
    return DemonstrationFilter(
        object_id=object, subject=subject, subject_prefix=subject_prefix,
        include_retracted=include_retracted, created_from=created_from,
        created_before=created_before)


DemonstrationFilterDep = Annotated[DemonstrationFilter, Depends(demonstration_filter)]


def get_read_session(settings: SettingsDep) -> Iterator[Session]:
    """A consistent read-only view of the database for one request."""
    with session_scope(settings.database_url, snapshot=True) as session:
        yield session


def get_write_session(settings: SettingsDep) -> Iterator[Session]:
    """One transaction per request, committed before the response is sent, or rolled back.

    Committed first so that an answer always means the write is durable; rolled back on any
    error.
    """
    with session_scope(settings.database_url, write=True) as session:
        yield session


ReadSessionDep = Annotated[Session, Depends(get_read_session)]
WriteSessionDep = Annotated[Session, Depends(get_write_session, scope="function")]


#: Declares the Bearer token in the schema; the header is read as sent (below), so that a
#: malformed one is a 401 rather than an anonymous request.
bearer_token = HTTPBearer(auto_error=False, scheme_name="token", description=(
    "An API token: `inhand token create --role operator|admin|robot --name N`, or the one in "
    "the link `inhand serve` prints"))


async def get_identity_or_none(
    settings: SettingsDep, request: Request,
    _declared: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_token)],
) -> Identity | None:
    """The token's identity if the request carries one (401 if it is bad), else None.

    Only a token needs the database (in the thread pool).
    """
    authorization = request.headers.get("authorization")
    if authorization is None:
        return None
    return await run_in_threadpool(authenticate, get_engine(settings.database_url),
                                   authorization)


async def get_identity(
    identity: Annotated[Identity | None, Depends(get_identity_or_none)],
) -> Identity:
    """Any valid token (401 without one).

    This and the role checks are async: they never block, and a sync dependency costs a hop to
    the thread pool and back.
    """
    if identity is None:
        missing_token()
    return identity


async def require_reader(
    settings: SettingsDep, identity: Annotated[Identity | None, Depends(get_identity_or_none)]
) -> None:
    """Reads are open unless the lab set read_access = token."""
    if settings.read_access == "token" and identity is None:
        missing_token()


async def require_operator(identity: Annotated[Identity, Depends(get_identity)]) -> Identity:
    """A token that may record and retract demonstrations and claim queries."""
    return require_role(identity, OPERATOR_ROLES)


async def require_executor(identity: Annotated[Identity, Depends(get_identity)]) -> Identity:
    """A token that may record the robot's executions (a robot's own, or an operator's)."""
    return require_role(identity, ("robot", "operator", "admin"))


async def require_admin(identity: Annotated[Identity, Depends(get_identity)]) -> Identity:
    """A token that may change expert overrides, settings and tokens."""
    return require_role(identity, ("admin",))


TokenHolder = Annotated[Identity, Depends(get_identity)]
Operator = Annotated[Identity, Depends(require_operator)]
Executor = Annotated[Identity, Depends(require_executor)]
Admin = Annotated[Identity, Depends(require_admin)]


class WriteTransaction:
    """A write transaction not begun yet, for a token not checked yet, run in one thread hop.

    `run(work)` checks the token and its role, then takes the writer lock, runs `work(session,
    identity)` and commits before it returns, all in one hop to the thread pool (a token check of
    its own costs a second hop, a quarter of a write's time). The token is checked before the writer
    lock and BEGIN: a request with a bad one never queues for either.
    """

    def __init__(self, database_url: str, authorization: str, roles: tuple[str, ...]) -> None:
        self._database_url = database_url
        self._authorization = authorization
        self._roles = roles

    async def run(self, work: Callable[[Session, Identity], Answer]) -> Answer:
        """Run `work(session, identity)` and commit it (or roll back on any error) before returning.

        401 for a bad token and 403 for one of another role, before any of it.
        """

        def in_transaction() -> Answer:
            identity = require_role(authenticate(get_engine(self._database_url),
                                                 self._authorization), self._roles)
            with session_scope(self._database_url, write=True) as session:
                return work(session, identity)

        return await run_in_threadpool(in_transaction)


async def get_operator_write(
    settings: SettingsDep, request: Request,
    _declared: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_token)],
) -> WriteTransaction:
    """An operator's (or admin's) write transaction, neither checked nor begun yet.

    A request without a token is refused here (401, no database), the token itself is checked
    when the route runs the transaction.
    """
    authorization = request.headers.get("authorization")
    if authorization is None:
        missing_token()
    return WriteTransaction(settings.database_url, authorization, OPERATOR_ROLES)


OperatorWrite = Annotated[WriteTransaction, Depends(get_operator_write)]
