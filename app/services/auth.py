"""API tokens with roles, and the write log that says which token made each write."""

from __future__ import annotations

import hashlib
import secrets
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Literal, NoReturn, get_args

from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import Engine, insert, select
from sqlalchemy.orm import Session

from app.db.tables import ApiTokenRow, WriteLogRow
from app.db.token_lookup import find_token
from app.errors import Conflict, Forbidden, InvalidInput, NotFound, Unauthorized
from app.services.limits import MAX_NAME_LENGTH, clean_text

#: operator: record demonstrations and claim queries; admin: also overrides, settings and
#: tokens; robot: only record the robot's executions (and read).
Role = Literal["operator", "admin", "robot"]
ROLES: tuple[Role, ...] = get_args(Role)
#: Name of the token `inhand serve` makes for the person at the machine (one live at a time).
LOCAL_ADMIN_NAME = "local-admin (inhand serve)"
TOKEN_PREFIX = "inh_"


@dataclass(frozen=True, slots=True)
class Identity:
    """Who a request acts as."""

    token_id: int
    name: str
    role: str


class TokenPublic(BaseModel):
    """A token as listed: never the token itself, nor its hash."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    name: str
    role: str
    created_at: datetime
    revoked_at: datetime | None


class TokenCreated(TokenPublic):
    """A token just made, with the token itself."""

    token: str = Field(description="shown once; only its hash is stored")


def hash_token(token: str) -> str:
    """The stored form of a token."""
    return hashlib.sha256(token.encode()).hexdigest()


def create_token(
    session: Session, *, name: str, role: str, identity: Identity | None = None
) -> TokenCreated:
    """Make a token and log the write (made by `identity`, None outside the API).

    The answer holds the token itself, shown this once and never stored.
    """
    if role not in ROLES:
        raise InvalidInput(f"unknown role {role!r}; allowed: {', '.join(ROLES)}", ("body", "role"))
    name = clean_text(name, "name", limit=MAX_NAME_LENGTH, required=True)
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    row = ApiTokenRow(name=name, role=role, token_hash=hash_token(token),
                      created_at=datetime.now(UTC))
    session.add(row)
    session.flush()
    log_write(session, identity, "token.create", f"{row.id} {row.role} {row.name}")
    return TokenCreated(**TokenPublic.model_validate(row).model_dump(), token=token)


def list_tokens(session: Session) -> list[TokenPublic]:
    """Every token, newest first (hashes stay server-side)."""
    return [TokenPublic.model_validate(row)
            for row in session.scalars(select(ApiTokenRow).order_by(ApiTokenRow.id.desc()))]


def revoke_token(
    session: Session, token_id: int, identity: Identity | None = None, *, own_token: bool = False
) -> TokenPublic:
    """Revoke a token and log the write; it is refused from the next request on.

    Two revocations are refused (Conflict), so that nobody locks the lab's API out by accident:
    the last live admin token (nobody could manage tokens or settings any more), and the token
    the request itself is made with unless `own_token` says that is meant."""
    row = session.get(ApiTokenRow, token_id)
    if row is None:
        raise NotFound(f"no token {token_id}", ("path", "token_id"))
    if row.revoked_at is None:
        if identity is not None and identity.token_id == token_id and not own_token:
            raise Conflict(f"token {token_id} is the one this request is made with; revoking it "
                           "signs you out: repeat with own_token=true if that is meant",
                           ("query", "own_token"))
        if row.role == "admin" and _live_admin_count(session) == 1:
            raise Conflict(f"token {token_id} is the last admin token; without one nobody can "
                           "manage tokens or settings through the API: create another admin "
                           "token first", ("path", "token_id"))
        row.revoked_at = datetime.now(UTC)
    log_write(session, identity, "token.revoke", str(token_id))
    return TokenPublic.model_validate(row)


def _live_admin_count(session: Session) -> int:
    """How many admin tokens are not revoked."""
    return len(session.scalars(select(ApiTokenRow.id).where(
        ApiTokenRow.role == "admin", ApiTokenRow.revoked_at.is_(None))).all())


def renew_local_admin(session: Session) -> str:
    """Revoke the previous `inhand serve` admin token and make a new one."""
    for row in session.scalars(select(ApiTokenRow).where(
            ApiTokenRow.name == LOCAL_ADMIN_NAME, ApiTokenRow.revoked_at.is_(None))):
        row.revoked_at = datetime.now(UTC)
    return create_token(session, name=LOCAL_ADMIN_NAME, role="admin").token


def missing_token() -> NoReturn:
    """Refuse a request that needs a token and has none (401)."""
    raise Unauthorized("an API token is required: send 'Authorization: Bearer <token>' "
                       "(make one with `inhand token create`)", ("header", "authorization"))


def authenticate(engine: Engine, authorization: str | None) -> Identity:
    """The identity behind an `Authorization: Bearer <token>` header (401 if none)."""
    if not authorization:
        missing_token()
    scheme, _, token = authorization.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        raise Unauthorized("Authorization must be 'Bearer <token>'", ("header", "authorization"))
    stored = find_token(engine, hash_token(token.strip()))
    if stored is None or stored.revoked:
        raise Unauthorized("unknown or revoked token", ("header", "authorization"))
    return Identity(token_id=stored.id, name=stored.name, role=stored.role)


def require_role(identity: Identity, allowed: tuple[str, ...]) -> Identity:
    """The identity if its role is allowed, else 403."""
    if identity.role not in allowed:
        raise Forbidden(f"role {identity.role!r} may not do this; needs {' or '.join(allowed)}",
                        ("header", "authorization"))
    return identity


def log_write(session: Session, identity: Identity | None, action: str, target: str = "") -> None:
    """Record which token made a write, in the write's own transaction."""
    log_writes(session, identity, action, [target])


def log_writes(
    session: Session, identity: Identity | None, action: str, targets: Sequence[str]
) -> None:
    """Record which token made writes of one action, one row per target, in one statement."""
    now, token_id = datetime.now(UTC), identity.token_id if identity else None
    session.connection().execute(insert(WriteLogRow), [  # past the ORM, as db.repository
        {"created_at": now, "token_id": token_id, "action": action, "target": target[:256]}
        for target in targets])
