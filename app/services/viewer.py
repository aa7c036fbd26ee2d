"""The 3D view of a browser session and the grasp thumbnails, checked against the catalog."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from app.services.errors import InvalidInput, NotFound, Unavailable
from app.services.lab_state import LabSnapshot
from app.viewer.sessions import ViewerError, ViewerHub, ViewStatus
from app.viewer.thumbnail_cache import ThumbnailCache

MAX_SEQUENCE = 64


def running(hub: ViewerHub | None) -> ViewerHub:
    """The viewer, or 503 when the lab runs without one (`--viewer-port 0`)."""
    if hub is None:
        raise Unavailable("the 3D viewer is not running (started with --viewer-port 0)")
    return hub


def _object(snapshot: LabSnapshot, object_id: str | None, location: tuple[str, ...]) -> None:
    if object_id is not None:
        snapshot.catalog.object_index(object_id, location)


def _session(call: Callable[[], ViewStatus]) -> ViewStatus:
    """Run a hub call, turning an unknown session into 404."""
    try:
        return call()
    except ViewerError as error:
        raise NotFound(str(error), ("path", "session")) from None


def status(hub: ViewerHub | None, session: str) -> ViewStatus:
    """What a session shows and how far its playback is."""
    return _session(lambda: running(hub).status(session))


def show(
    snapshot: LabSnapshot, hub: ViewerHub | None, *, session: str, grasp: int,
    object_id: str | None,
) -> ViewStatus:
    """Show one grasp, with the object placed in it, on the session's hand."""
    snapshot.catalog.grasp_index(grasp, ("body", "grasp"))
    _object(snapshot, object_id, ("body", "object"))
    return _session(lambda: running(hub).show(session, grasp, object_id))


def play(
    snapshot: LabSnapshot, hub: ViewerHub | None, *, session: str, grasps: Sequence[int],
    object_id: str | None, loop: bool = False,
) -> ViewStatus:
    """Play a sequence on the session's hand, grasp by grasp (joint interpolation)."""
    if not 1 <= len(grasps) <= MAX_SEQUENCE:
        raise InvalidInput(f"grasps must hold 1 to {MAX_SEQUENCE} grasp numbers",
                           ("body", "grasps"))
    for k, grasp in enumerate(grasps):
        snapshot.catalog.grasp_index(grasp, ("body", "grasps", k))
    _object(snapshot, object_id, ("body", "object"))
    return _session(lambda: running(hub).play(session, grasps, object_id, loop=loop))


def pause(hub: ViewerHub | None, session: str) -> ViewStatus:
    """Pause the session's playback."""
    return _session(lambda: running(hub).pause(session))


def resume(hub: ViewerHub | None, session: str) -> ViewStatus:
    """Resume the session's playback."""
    return _session(lambda: running(hub).resume(session))


def step(hub: ViewerHub | None, session: str, direction: int) -> ViewStatus:
    """Pause and go one grasp forward (1) or back (-1)."""
    return _session(lambda: running(hub).step(session, direction))


def thumbnail(
    snapshot: LabSnapshot, cache: ThumbnailCache, *, grasp: int, object_id: str | None
) -> Path:
    """The PNG of a grasp (holding the object if given)."""
    snapshot.catalog.grasp_index(grasp, ("path", "grasp_id"))
    _object(snapshot, object_id, ("query", "object"))
    return cache.path(grasp, object_id)
