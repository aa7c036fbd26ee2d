"""Read answers sent as prebuilt JSON bytes, memoised per (revision, path, query string).

A route computes its answer once per model revision and query (`AnswerMemo.json`); from then on
`MemoisedReads`, an ASGI middleware in front of FastAPI's routing, sends the same bytes to the
same request at the same revision without parsing parameters, solving dependencies or
validating a response: FastAPI's machinery costs far more than the memo lookup. It checks the
stored revision first (`LabCache.fresh`, microseconds), so a request that starts after a write
is acknowledged never gets an answer from before it. Requests carrying a token, and every
request when reads need one, go to the route, which checks the token.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import Response
from starlette.types import ASGIApp, Receive, Scope, Send

from app.api.deps import CacheDep, SnapshotDep
from app.services.lab.cache import LabCache, lab_cache
from app.services.lab.state import LabSnapshot

_JSON = b"application/json"


def _key(snapshot: LabSnapshot, scope: Scope) -> tuple[int, str, bytes]:
    return snapshot.revision, scope["path"], scope.get("query_string", b"")


@dataclass(frozen=True, slots=True)
class AnswerMemo:
    """A read route's lab snapshot, with the memo of its answers to this path and query."""

    cache: LabCache
    snapshot: LabSnapshot
    request: Request

    async def json(self, answer: Callable[[], BaseModel]) -> Response:
        """The JSON of `answer()` at the snapshot's revision for this request's path and query.

        The bytes sent before if there are any, else computed in the thread pool (a first answer
        may build the robot's model) and kept. A failing answer (4xx) is not kept.
        """
        key = _key(self.snapshot, self.request.scope)
        body = self.cache.answers.get(key)
        if body is None:
            body = await run_in_threadpool(lambda: answer().model_dump_json().encode())
            self.cache.answers.put(key, body)
        return Response(body, media_type="application/json")


def get_answer_memo(cache: CacheDep, snapshot: SnapshotDep, request: Request) -> AnswerMemo:
    """The request's snapshot and answer memo (FastAPI shares the snapshot with the route)."""
    return AnswerMemo(cache, snapshot, request)


AnswerMemoDep = Annotated[AnswerMemo, Depends(get_answer_memo)]


class MemoisedReads:
    """Answer an anonymous GET from the memo if answered at the stored revision, else pass it on."""

    def __init__(self, app: ASGIApp, *, database_url: str, open_reads: bool) -> None:
        self.app = app
        self.database_url = database_url
        self.open_reads = open_reads

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        body = self._memoised(scope) if self.open_reads else None
        if body is None:
            await self.app(scope, receive, send)
            return
        await send({"type": "http.response.start", "status": 200,
                    "headers": [(b"content-type", _JSON),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})

    def _memoised(self, scope: Scope) -> bytes | None:
        if scope["type"] != "http" or scope["method"] != "GET":
            return None
        cache = lab_cache(self.database_url)
        if not cache.answers.holds_path(scope["path"]):
            return None
        if any(name == b"authorization" for name, _ in scope["headers"]):
            return None  # the route checks the token (401 if it is bad)
        snapshot = cache.fresh()
        return None if snapshot is None else cache.answers.get(_key(snapshot, scope))
