"""ASGI middleware: body size limit, security headers, 405 for unknown methods, 422 for controls.

A request body size limit, security headers on every response, 405 for a method a path does
not have, 422 for control characters in a query.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from urllib.parse import parse_qsl

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.api.errors import send_error

SECURITY_HEADERS = {
    b"x-content-type-options": b"nosniff",
    b"referrer-policy": b"no-referrer",
    b"x-frame-options": b"SAMEORIGIN",
    b"cross-origin-opener-policy": b"same-origin",
}


#: Characters no query parameter may hold (a regex character class body, also in the schema).
CONTROL_CHARACTERS = r"\x00-\x1f\x7f"
_CONTROL = re.compile(f"[{CONTROL_CHARACTERS}]")


class _TooLarge(Exception):
    pass


class BodySizeLimit:
    """Answer 413 to a request whose body is larger than `max_bytes`, declared or streamed.

    Paths starting with a prefix of `larger` have that prefix's limit instead.
    """

    def __init__(self, app: ASGIApp, *, max_bytes: int,
                 larger: Mapping[str, int] | None = None) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.larger = dict(larger or {})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = next((size for prefix, size in self.larger.items()
                      if scope["path"].startswith(prefix)), self.max_bytes)
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > limit):
            await self._refuse(send, limit)
            return
        seen = 0
        started = False

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise _TooLarge
            return message

        async def tracking_send(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except _TooLarge:
            if not started:
                await self._refuse(send, limit)

    async def _refuse(self, send: Send, limit: int) -> None:
        await send_error(send, 413, ["body"], f"request body larger than {limit} bytes",
                         "TooLarge")


class SecurityHeaders:
    """Add SECURITY_HEADERS to every HTTP response."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", [])}
                message["headers"] = list(message.get("headers", [])) + [
                    (k, v) for k, v in SECURITY_HEADERS.items() if k not in present]
            await send(message)

        await self.app(scope, receive, send_with_headers)


class QueryTextGuard:
    """Answer 422 to a query parameter holding control characters: no route has to check.

    A NUL byte cannot even be stored in PostgreSQL text.
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope.get("query_string"):
            text = scope["query_string"].decode("latin-1")
            for name, value in parse_qsl(text, keep_blank_values=True, encoding="utf-8",
                                         errors="replace"):
                if _CONTROL.search(value) or _CONTROL.search(name):
                    await send_error(send, 422, ["query", name], "query parameters must not "
                                     "contain control characters", "control_characters")
                    return
        await self.app(scope, receive, send)


@dataclass(frozen=True, slots=True)
class PathMethods:
    """One path of the API as the schema lists it: what it matches and its methods."""

    path: str
    pattern: re.Pattern[str]
    methods: frozenset[str]


class AllowedMethods:
    """Answer 405, with an Allow header of the path's methods, to any method the schema lacks.

    OPTIONS, HEAD, PATCH... and a DELETE of a read-only path are answered before routing: routing
    alone would pass `DELETE /demonstrations/export.csv` on to `/demonstrations/{id}` (a 422 for the
    id) and an unknown method to the pages (a 404 or their own Allow). `paths` are in the order the
    schema's paths match (concrete ones before templated ones, as in OpenAPI).
    """

    def __init__(self, app: ASGIApp, *, paths: Sequence[PathMethods]) -> None:
        self.app = app
        self.concrete = {p.path: p for p in paths if "{" not in p.path}
        self.templated = [p for p in paths if "{" in p.path]

    def _path(self, path: str) -> PathMethods | None:
        found = self.concrete.get(path)
        if found is None:
            found = next((p for p in self.templated if p.pattern.match(path)), None)
        return found

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        found = self._path(scope["path"]) if scope["type"] == "http" else None
        if found is None or scope["method"] in found.methods:
            await self.app(scope, receive, send)
            return
        allowed = ", ".join(sorted(found.methods))
        await send_error(send, 405, ["method"], f"{found.path} does not take "
                         f"{scope['method']}; allowed: {allowed}", "method_not_allowed",
                         headers={"Allow": allowed})
