"""Leasing queries to recording stations."""

from __future__ import annotations

from fastapi import APIRouter, Response

from app.api.contract import error_responses, link
from app.api.deps import CacheDep, ClockDep, Operator, SettingsDep, WriteSessionDep
from app.api.schemas import ClaimCreate, GraspPath, ObjectPath
from app.api.strict_json import StrictJsonRoute
from app.services.active import claims
from app.services.active.claims import ClaimPublic

router = APIRouter(prefix="/queries", tags=["active learning"], route_class=StrictJsonRoute)


@router.post("/claim", response_model=ClaimPublic, status_code=201, responses={
    201: {"description": "Leased", "links": {"ReleaseClaim": link(
        "release_claim", object_id="/query/object", start="/query/start", goal="/query/goal")}},
    **error_responses(404)})
def claim_query(
    identity: Operator,
    body: ClaimCreate,
    session: WriteSessionDep,
    cache: CacheDep,
    settings: SettingsDep,
    clock: ClockDep,
) -> ClaimPublic:
    """Lease the highest-ranked unclaimed query; released on submission or expiry."""
    return claims.claim(
        session=session,
        cache=cache,
        identity=identity,
        object_id=body.object,
        station=body.station,
        lease_seconds=body.lease_seconds,
        default_lease_seconds=settings.claim_seconds,
        now=clock(),
    )


@router.delete("/claims/{object_id}/{start}/{goal}", status_code=204,
               responses=error_responses(404))
def release_claim(
    _operator: Operator,
    object_id: ObjectPath,
    start: GraspPath,
    goal: GraspPath,
    session: WriteSessionDep,
) -> Response:
    """Give a leased query back before its lease ends."""
    claims.give_back(session, object_id, start, goal)
    return Response(status_code=204)
