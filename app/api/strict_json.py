"""JSON bodies with a key given twice are refused.

Which value was meant is ambiguous; bodies that are not UTF-8 are a 422 like any other malformed
JSON.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi.exceptions import RequestValidationError
from fastapi.routing import APIRoute
from starlette.requests import Request
from starlette.responses import Response


class _DuplicateKey(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _refuse_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    for key, value in pairs:
        if key in seen:
            raise _DuplicateKey(key)
        seen[key] = value
    return seen


class StrictJsonRoute(APIRoute):
    """An APIRoute whose JSON body may not repeat a key (422 naming it)."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def strict_handler(request: Request) -> Response:
            if request.headers.get("content-type", "").startswith("application/json"):
                body = await request.body()  # cached: the handler reads it again
                try:
                    json.loads(body or b"null", object_pairs_hook=_refuse_duplicates)
                except UnicodeDecodeError:
                    raise RequestValidationError([{
                        "loc": ("body",), "type": "json_invalid", "input": None,
                        "msg": "the body is not JSON in UTF-8"}]) from None
                except _DuplicateKey as duplicate:
                    raise RequestValidationError([{
                        "loc": ("body", duplicate.key), "type": "duplicate_key",
                        "msg": f"key {duplicate.key!r} appears more than once", "input": None,
                    }]) from None
                except ValueError:
                    pass  # malformed JSON: FastAPI's own 422 says where
            return await handler(request)

        return strict_handler
