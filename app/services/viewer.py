"""The 3D view of a browser session and the grasp thumbnails, checked against the catalog."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, Field

from app.errors import InvalidInput, NotFound
from app.services.lab.state import LabSnapshot
from app.services.limits import MAX_SEQUENCE_LENGTH
from app.viewer.framing import CameraView
from app.viewer.sessions import ViewerError, ViewerHub, ViewStatus
from app.viewer.thumbnail_cache import ThumbnailCache


class ViewerInfo(BaseModel):
    """Whether the 3D viewer runs, where its websocket listens and how many views it holds."""

    enabled: bool
    port: int | None = Field(description="port of viser's websocket on this host; None if off")
    sessions: int


class ViewerSessionCreated(BaseModel):
    """A new view of the hand and the port of its websocket."""

    session: str
    port: int


class ViewCommandPublic(BaseModel):
    """What a session was last told to show."""

    kind: Literal["idle", "grasp", "sequence"]
    grasps: list[int]
    object: str | None
    loop: bool


class ViewStatusPublic(BaseModel):
    """What a session shows, how many views are connected and how far playback is."""

    session: str
    clients: int = Field(description="browser views connected to this session")
    command: ViewCommandPublic
    playing: bool
    paused: bool
    frame: int
    frames: int
    grasp_position: float = Field(description="grasps passed since the first (1.5: half way "
                                              "from the second to the third)")
    speed: float = Field(description="playback speed factor (1: grasps held 0.8 s, moves 1 s)")

    @classmethod
    def from_status(cls, status: ViewStatus) -> ViewStatusPublic:
        """The public form of a hub's status (object ids named `object`, as everywhere)."""
        command = status.command
        return cls(session=status.session, clients=status.clients,
                   command=ViewCommandPublic(kind=command.kind, grasps=list(command.grasps),
                                             object=command.object_id, loop=command.loop),
                   playing=status.playing, paused=status.paused, frame=status.frame,
                   frames=status.frames, grasp_position=status.grasp_position,
                   speed=status.speed)


def require_viewer(hub: ViewerHub | None) -> ViewerHub:
    """The viewer, or NotFound when the lab runs without one (`--viewer-port 0`).

    A permanent configuration, not a failure worth retrying.
    """
    if hub is None:
        raise NotFound("the 3D viewer is not running on this server (it was started with "
                       "--viewer-port 0; GET /viewer says whether it runs)")
    return hub


def info(hub: ViewerHub | None) -> ViewerInfo:
    """Whether the viewer runs, its port and its number of sessions."""
    if hub is None:
        return ViewerInfo(enabled=False, port=None, sessions=0)
    return ViewerInfo(enabled=True, port=hub.port, sessions=hub.session_count())


def create_session(hub: ViewerHub | None) -> ViewerSessionCreated:
    """A new session of the running viewer."""
    running = require_viewer(hub)
    return ViewerSessionCreated(session=running.create_session(), port=running.port)


def _object(snapshot: LabSnapshot, object_id: str | None, location: tuple[str, ...]) -> None:
    if object_id is not None:
        snapshot.catalog.index_of_object(object_id, location)


def _in_known_session(call: Callable[[], ViewStatus]) -> ViewStatusPublic:
    """Run a hub call on a session; an unknown session is NotFound."""
    try:
        return ViewStatusPublic.from_status(call())
    except ViewerError as error:
        raise NotFound(str(error), ("path", "session")) from None


def status(hub: ViewerHub | None, session: str) -> ViewStatusPublic:
    """What a session shows and how far its playback is."""
    return _in_known_session(lambda: require_viewer(hub).status(session))


def show(
    snapshot: LabSnapshot, hub: ViewerHub | None, *, session: str, grasp: int,
    object_id: str | None,
) -> ViewStatusPublic:
    """Show one grasp, with the object placed in it, on the session's hand."""
    snapshot.catalog.index_of_grasp(grasp, ("body", "grasp"))
    _object(snapshot, object_id, ("body", "object"))
    return _in_known_session(lambda: require_viewer(hub).show(session, grasp, object_id))


def play(
    snapshot: LabSnapshot, hub: ViewerHub | None, *, session: str, grasps: Sequence[int],
    object_id: str | None, loop: bool = False,
) -> ViewStatusPublic:
    """Play a sequence on the session's hand, grasp by grasp (joint interpolation)."""
    if not 1 <= len(grasps) <= MAX_SEQUENCE_LENGTH:
        raise InvalidInput(f"grasps must hold 1 to {MAX_SEQUENCE_LENGTH} grasp numbers",
                           ("body", "grasps"))
    for k, grasp in enumerate(grasps):
        snapshot.catalog.index_of_grasp(grasp, ("body", "grasps", k))
    _object(snapshot, object_id, ("body", "object"))
    return _in_known_session(
        lambda: require_viewer(hub).play(session, grasps, object_id, loop=loop))


def pause(hub: ViewerHub | None, session: str) -> ViewStatusPublic:
    """Pause the session's playback."""
    return _in_known_session(lambda: require_viewer(hub).pause(session))


def resume(hub: ViewerHub | None, session: str) -> ViewStatusPublic:
    """Resume the session's playback."""
    return _in_known_session(lambda: require_viewer(hub).resume(session))


def step(hub: ViewerHub | None, session: str, direction: int) -> ViewStatusPublic:
    """Pause and go one grasp forward (1) or back (-1)."""
    return _in_known_session(lambda: require_viewer(hub).step(session, direction))


def look(hub: ViewerHub | None, session: str, view: CameraView) -> ViewStatusPublic:
    """Frame the session's camera on the hand and object from a view."""
    return _in_known_session(lambda: require_viewer(hub).look(session, view))


def set_speed(hub: ViewerHub | None, session: str, speed: float) -> ViewStatusPublic:
    """Set the session's playback speed (the schema checked its range)."""
    return _in_known_session(lambda: require_viewer(hub).set_speed(session, speed))


def thumbnail(
    snapshot: LabSnapshot, cache: ThumbnailCache, *, grasp: int, object_id: str | None
) -> Path:
    """The PNG of a grasp (holding the object if given)."""
    snapshot.catalog.index_of_grasp(grasp, ("path", "grasp_id"))
    _object(snapshot, object_id, ("query", "object"))
    return cache.path(grasp, object_id)
