"""Read answers sent as prebuilt JSON bytes, memoised per (revision, query) (lab_cache.answers)."""

from __future__ import annotations

from collections.abc import Callable, Hashable

from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool
from starlette.responses import Response

from app.services.lab_cache import LabCache
from app.services.lab_state import LabSnapshot


async def memoised_json(
    cache: LabCache, snapshot: LabSnapshot, query: tuple[Hashable, ...],
    answer: Callable[[], BaseModel],
) -> Response:
    """The JSON of `answer()` for `query` at the snapshot's revision: the bytes sent before if
    there are any (no thread, no validation), else computed in the thread pool (a first
    answer may build the robot's model) and kept."""
    key = (snapshot.revision, *query)
    body = cache.answers.get(key)
    if body is None:
        body = await run_in_threadpool(lambda: answer().model_dump_json().encode())
        cache.answers.put(key, body)
    return Response(body, media_type="application/json")
