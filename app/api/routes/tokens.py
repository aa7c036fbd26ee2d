"""API tokens (admin only)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.contract import error_responses, link
from app.api.deps import Admin, ReadSessionDep, WriteSessionDep
from app.api.schemas import QueryBool, RecordId, TokenCreate
from app.api.strict_json import StrictJsonRoute
from app.services import auth
from app.services.auth import TokenCreated, TokenPublic

router = APIRouter(prefix="/tokens", tags=["tokens"], route_class=StrictJsonRoute)


@router.post("", response_model=TokenCreated, status_code=201, responses={
    201: {"description": "Made; the token is shown this once", "links": {
        "RevokeToken": link("revoke_token", token_id="/id")}}})
def create_token(identity: Admin, body: TokenCreate, session: WriteSessionDep) -> TokenCreated:
    """Make a token; the answer is the only time the token itself is shown."""
    return auth.create_token(session, name=body.name, role=body.role, identity=identity)


@router.get("", response_model=list[TokenPublic])
def list_tokens(_admin: Admin, session: ReadSessionDep) -> list[TokenPublic]:
    """Every token, newest first."""
    return auth.list_tokens(session)


@router.delete("/{token_id}", response_model=TokenPublic,
               responses=error_responses(404, 409))
def revoke_token(
    identity: Admin, token_id: RecordId, session: WriteSessionDep,
    own_token: Annotated[QueryBool, Query(description=(
        "true to revoke the token this request is made with (which signs you out); without "
        "it that is refused with 409"))] = False,
) -> TokenPublic:
    """Revoke a token.

    Refused with 409: the last admin token, and the token in use unless own_token=true. Revoking
    a revoked token answers it unchanged.
    """
    return auth.revoke_token(session, token_id, identity, own_token=own_token)
