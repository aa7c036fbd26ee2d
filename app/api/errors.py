"""How errors become answers: every 4xx and 5xx body in FastAPI's 422 shape, built only here.

The shape is {"detail": [{"loc": [...], "msg": "...", "type": "..."}]}, naming the field and
what is allowed.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from sqlalchemy.exc import InterfaceError, OperationalError
from starlette.exceptions import HTTPException
from starlette.types import Send

from app.errors import ServiceError

Location = Sequence[str | int]

#: What each error status means, as the schema and docs/api.md say.
STATUS_MEANINGS: dict[int, str] = {
    401: "No token, a malformed Authorization header, or an unknown or revoked token.",
    403: "The token is valid but its role may not do this (the message names the roles "
         "that may).",
    404: "No such record (the message names it), or a feature this server runs without.",
    405: "The path does not take this method (the Allow header lists those it takes).",
    409: "Valid, but it clashes with the stored state (e.g. already retracted, an "
         "Idempotency-Key reused for another request, the last admin token).",
    413: "The request body is larger than the service takes (nothing was read or stored).",
    415: "A body in a format the operation does not read (the message lists those it does).",
    422: "Invalid input: `detail[].loc` names the field and `msg` says what is allowed; "
         "nothing was stored.",
    503: "The database is locked, full or unreachable; nothing was stored, retry after the "
         "Retry-After header's seconds.",
}


class ErrorDetail(BaseModel):
    """One problem with a request: where it is and what is allowed."""

    loc: list[str | int] = Field(description="where: body, query, path or header, then the "
                                             "field (and index)")
    msg: str = Field(description="what is wrong and what is allowed")
    type: str = Field(description="a stable name of the kind of problem")


class ErrorBody(BaseModel):
    """The body of every 4xx and 5xx answer."""

    detail: list[ErrorDetail]


def error_body(details: Iterable[tuple[Location, str, str]]) -> dict[str, list[dict[str, object]]]:
    """Given (location, message, type) of each problem, return the answer's body."""
    return {"detail": [{"loc": list(location), "msg": message, "type": kind}
                       for location, message, kind in details]}


def error_response(
    status_code: int, location: Location, message: str, kind: str,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    """An answer naming one problem."""
    return JSONResponse(status_code=status_code, headers=headers,
                        content=error_body([(location, message, kind)]))


async def send_error(send: Send, status_code: int, location: Location, message: str,
                     kind: str, headers: dict[str, str] | None = None) -> None:
    """Send an answer naming one problem from ASGI middleware (before any route runs)."""
    body = json.dumps(error_body([(location, message, kind)])).encode()
    await send({"type": "http.response.start", "status": status_code,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode()),
                            *((k.lower().encode(), v.encode())
                              for k, v in (headers or {}).items())]})
    await send({"type": "http.response.body", "body": body})


def _service_error(_request: Request, error: Exception) -> JSONResponse:
    """A ServiceError: its status, the field's location and what is allowed."""
    assert isinstance(error, ServiceError)
    return error_response(error.status_code, error.location, error.message,
                          type(error).__name__)


def _invalid_request(_request: Request, error: Exception) -> JSONResponse:
    """FastAPI's 422 without echoing the input back.

    It may not even be encodable, e.g. a lone surrogate, and it may be large. where the problem
    is and what is allowed.
    """
    assert isinstance(error, RequestValidationError)
    return JSONResponse(status_code=422, content=error_body(
        (e.get("loc", ()), str(e.get("msg", "")), str(e.get("type", "")))
        for e in error.errors()))


def _database_unavailable(_request: Request, error: Exception) -> JSONResponse:
    """Locked, full or unreachable database: 503, nothing was committed, retrying is safe."""
    reason = str(getattr(error, "orig", error)).splitlines()[0][:200]
    return error_response(503, [], f"database unavailable ({reason}); nothing was stored, "
                          "retry shortly", "Unavailable", headers={"Retry-After": "1"})


def _http_error(_request: Request, error: Exception) -> JSONResponse:
    """Starlette's own errors (an unknown path, a body that is not UTF-8) in the one shape."""
    assert isinstance(error, HTTPException)
    return error_response(error.status_code, [], str(error.detail), "HTTPError",
                          headers=dict(error.headers or {}))


def add_error_handlers(app: FastAPI) -> None:
    """Answer service errors, invalid requests and an unavailable database in the one shape."""
    app.add_exception_handler(HTTPException, _http_error)
    app.add_exception_handler(ServiceError, _service_error)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    app.add_exception_handler(OperationalError, _database_unavailable)
    app.add_exception_handler(InterfaceError, _database_unavailable)
