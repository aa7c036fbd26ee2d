"""API tokens (admin only)."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import Admin, ReadSessionDep, WriteSessionDep
from app.api.schemas import RecordId, TokenCreate
from app.api.strict_json import StrictJsonRoute
from app.services import auth
from app.services.auth import TokenCreated, TokenPublic

router = APIRouter(prefix="/tokens", tags=["tokens"], route_class=StrictJsonRoute)


@router.post("", response_model=TokenCreated, status_code=201)
def create_token(body: TokenCreate, session: WriteSessionDep, identity: Admin) -> TokenCreated:
    """Make a token; the answer is the only time the token itself is shown."""
    return auth.create_token(session, name=body.name, role=body.role, identity=identity)


@router.get("", response_model=list[TokenPublic])
def list_tokens(session: ReadSessionDep, _admin: Admin) -> list[TokenPublic]:
    """Every token, newest first."""
    return auth.list_tokens(session)


@router.delete("/{token_id}", response_model=TokenPublic)
def revoke_token(token_id: RecordId, session: WriteSessionDep, identity: Admin) -> TokenPublic:
    """Revoke a token."""
    return auth.revoke_token(session, token_id, identity)
