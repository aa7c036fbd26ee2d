"""The viser server beside the API, with one view of the hand per browser session.

The page asks the API for a session id and embeds viser's own client (served by FastAPI) in an
iframe whose websocket URL carries it: `ws://host:port/?sid=<id>`. When a client connects, the
hub reads that id back from the websocket request, builds a `HandScene` on the client's own
scene and files it under the session; REST calls on the session (show, play, pause, step)
then move only that session's hands. The last command is kept, so a client that connects
late, reloads or reconnects shows the same thing. Two tabs are two sessions and never see each
other's hand move.

viser 1.1 has no public way to read the URL a client connected with: `live_connections` is the
one place that touches its private state, and the hub calls it once at start so a viser that
changed fails at start-up, not on the first client.
"""

from __future__ import annotations

import asyncio
import secrets
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, Literal
from urllib.parse import parse_qs, urlsplit

import viser

from app.viewer.framing import CameraView
from app.viewer.scene import HandScene

#: Camera of a new client: between the palmar and the thumb side, a little above (world z =
#: forearm axis, palm facing -y).
CAMERA_POSITION = (0.15, -0.2, 0.29)
CAMERA_LOOK_AT = (0.0, -0.04, 0.225)
#: Sessions without a client are forgotten after this long (seconds), and at most this many kept.
SESSION_IDLE_TIMEOUT = 30 * 60.0
MAX_SESSIONS = 256

CommandKind = Literal["idle", "grasp", "sequence"]


class ViewerError(Exception):
    """The viewer cannot do what was asked (no such session, viewer not running)."""


def viser_client_dir() -> Path:
    """The directory of the web client shipped in the viser wheel (a single index.html)."""
    return Path(viser.__file__).resolve().parent / "client" / "build"


@cache
def embedded_client_page(stylesheet: str) -> str:
    """Given a stylesheet's URL, return viser's client page with it linked last in the head.

    The pages embed the client and hide, by CSS, what an operator does not need (the software-WebGL
    notice, the connection panel); viser 1.1 has no option for either."""
    page = (viser_client_dir() / "index.html").read_text(encoding="utf-8")
    head_end = page.rfind("</head>")
    if head_end < 0:
        raise RuntimeError(f"viser {viser.__version__}: its client page has no </head>")
    link = f'<link rel="stylesheet" href="{stylesheet}">'
    return page[:head_end] + link + page[head_end:]


def live_connections(server: viser.ViserServer) -> dict[int, Any]:
    """Given a running server, return its websocket connections by client id.

    This is private state of viser 1.1: `ViserServer._websock_server._live_connections`, websockets
    ServerConnection values whose `.request.path` is the URL path the client connected to."""
    try:
        connections = server._websock_server._live_connections
    except AttributeError as error:
        raise RuntimeError(
            f"viser {viser.__version__} no longer has ViserServer._websock_server."
            "_live_connections; app/viewer/sessions.py needs a new way to read a client's "
            "websocket URL"
        ) from error
    if not isinstance(connections, dict):
        raise RuntimeError(f"viser {viser.__version__}: _live_connections is not a dict")
    return connections


def client_session_id(server: viser.ViserServer, client: viser.ClientHandle) -> str | None:
    """Given a connected client, return the `sid` query parameter of its websocket URL."""
    connection = live_connections(server).get(client.client_id)
    if connection is None:  # it left before its connect callback ran
        return None
    values = parse_qs(urlsplit(connection.request.path).query).get("sid")
    return values[0] if values else None


@dataclass(frozen=True, slots=True)
class ViewCommand:
    """What a session shows: nothing, one grasp, or a sequence played (optionally looping)."""

    kind: CommandKind = "idle"
    grasps: tuple[int, ...] = ()
    object_id: str | None = None
    loop: bool = False


@dataclass(frozen=True, slots=True)
class ViewStatus:
    """A session's command and playback state.

    `grasp_position` counts grasps from 0 (1.5 is half way from the second grasp to the third)."""

    session: str
    clients: int
    command: ViewCommand
    playing: bool
    paused: bool
    frame: int
    frames: int
    grasp_position: float
    speed: float


@dataclass
class _Session:
    id: str
    command: ViewCommand = field(default_factory=ViewCommand)
    paused: bool = False
    speed: float = 1.0
    scenes: dict[int, HandScene] = field(default_factory=dict)
    last_seen: float = field(default_factory=time.monotonic)


SceneFactory = Callable[[viser.ClientHandle], HandScene]


class ViewerHub:
    """A viser server and the sessions of the pages that embed it."""

    def __init__(self, server: viser.ViserServer, scene_factory: SceneFactory = HandScene) -> None:
        live_connections(server)  # fail now if viser's private state moved
        self._server = server
        self._scene_factory = scene_factory
        self._lock = threading.Lock()
        self._sessions: dict[str, _Session] = {}
        # No share button: it tunnels the scene through an outside service, and a lab's
        # recordings must not leave the lab. The control panel starts minimised.
        server.gui.configure_theme(show_share_button=False, show_logo=False)
        server.gui.main_panel.minimize()
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    @classmethod
    def start(cls, *, host: str, port: int) -> ViewerHub:
        """Start a viser server on exactly host:port, the one the pages are told.

        Viser silently moves to the next free port; that is an error here."""
        server = viser.ViserServer(host=host, port=port, verbose=False)
        if server.get_port() != port:
            actual = server.get_port()
            server.stop()
            raise RuntimeError(
                f"the 3D viewer cannot listen on {host}:{port} (in use? viser offered {actual});"
                " free the port or choose another with --viewer-port (0 runs without the viewer)"
            )
        return cls(server)

    @property
    def port(self) -> int:
        """The port the viser websocket listens on."""
        return self._server.get_port()

    def stop(self) -> None:
        """Stop every session's playback and the viser server."""
        with self._lock:
            scenes = [s for session in self._sessions.values() for s in session.scenes.values()]
            self._sessions.clear()
        for scene in scenes:
            scene.stop()
        self._server.stop()

    def create_session(self) -> str:
        """Open a new session and return its id (22 URL-safe characters)."""
        session = _Session(id=secrets.token_urlsafe(16))
        with self._lock:
            self._forget_idle()
            self._sessions[session.id] = session
        return session.id

    def session_count(self) -> int:
        """How many sessions are open."""
        with self._lock:
            return len(self._sessions)

    def status(self, session_id: str) -> ViewStatus:
        """The command and playback state of a session."""
        session = self._session(session_id)
        scenes = list(session.scenes.values())
        scene = scenes[0] if scenes and session.command.kind == "sequence" else None
        return ViewStatus(
            session=session.id, clients=len(scenes), command=session.command,
            playing=any(s.playing for s in scenes), paused=session.paused,
            frame=scene.frame_index if scene is not None else 0,
            frames=scene.frame_count if scene is not None else 0,
            grasp_position=scene.grasp_position if scene is not None else 0.0,
            speed=session.speed,
        )

    def show(self, session_id: str, grasp_id: int, object_id: str | None) -> ViewStatus:
        """Show one grasp (with the object) on the session's hands."""
        return self._command(session_id, ViewCommand("grasp", (grasp_id,), object_id))

    def play(
        self, session_id: str, grasp_ids: Sequence[int], object_id: str | None, *,
        loop: bool = False,
    ) -> ViewStatus:
        """Play a grasp sequence, interpolating joints from grasp to grasp (paper IV)."""
        return self._command(
            session_id, ViewCommand("sequence", tuple(grasp_ids), object_id, loop))

    def pause(self, session_id: str) -> ViewStatus:
        """Pause the session's playback where it is."""
        return self._playback(session_id, paused=True, action=HandScene.pause)

    def resume(self, session_id: str) -> ViewStatus:
        """Resume a paused playback."""
        return self._playback(session_id, paused=False, action=HandScene.resume)

    def step(self, session_id: str, direction: int = 1) -> ViewStatus:
        """Pause and move to the next (direction 1) or previous (-1) grasp of the sequence."""
        return self._playback(session_id, paused=True,
                              action=lambda scene: scene.step_grasp(direction))

    def look(self, session_id: str, view: CameraView) -> ViewStatus:
        """Frame the session's cameras on the hand and object from a view (reset, palm, ...)."""
        session = self._session(session_id)
        with self._lock:
            scenes = list(session.scenes.values())
        for scene in scenes:
            scene.look(view)
        return self.status(session_id)

    def set_speed(self, session_id: str, speed: float) -> ViewStatus:
        """Play the session's sequences at a speed factor (1: grasps held 0.8 s, moves 1 s)."""
        session = self._session(session_id)
        with self._lock:
            session.speed = speed
            scenes = list(session.scenes.values())
        for scene in scenes:
            scene.set_speed(speed)
        return self.status(session_id)

    def _session(self, session_id: str) -> _Session:
        with self._lock:
            session = self._sessions.get(session_id)
            if session is None:
                raise ViewerError(f"no viewer session {session_id!r} (expired? reload the page)")
            session.last_seen = time.monotonic()
            return session

    def _command(self, session_id: str, command: ViewCommand) -> ViewStatus:
        session = self._session(session_id)
        with self._lock:
            session.command, session.paused = command, False
            scenes = list(session.scenes.values())
        for scene in scenes:
            _apply(scene, command)
        return self.status(session_id)

    def _playback(
        self, session_id: str, *, paused: bool, action: Callable[[HandScene], None]
    ) -> ViewStatus:
        session = self._session(session_id)
        with self._lock:
            if session.command.kind == "sequence":
                session.paused = paused
            scenes = list(session.scenes.values())
        if session.command.kind == "sequence":
            for scene in scenes:
                action(scene)
        return self.status(session_id)

    def _forget_idle(self) -> None:
        """Drop sessions idle too long without clients, then the oldest beyond the cap.

        The caller holds the lock."""
        now = time.monotonic()
        for key in [k for k, s in self._sessions.items()
                    if not s.scenes and now - s.last_seen > SESSION_IDLE_TIMEOUT]:
            del self._sessions[key]
        idle = sorted((s for s in self._sessions.values() if not s.scenes),
                      key=lambda s: s.last_seen)
        for session in idle[:max(0, len(self._sessions) - MAX_SESSIONS + 1)]:
            del self._sessions[session.id]

    def _connect(self, client: viser.ClientHandle) -> None:
        """Runs in viser's thread pool: build the client's scene and show its session's view."""
        session_id = client_session_id(self._server, client)
        with self._lock:
            session = self._sessions.get(session_id or "")
        if session is None:
            client.scene.add_label("/notice", "No session: open this view from the inhand page.",
                                   position=CAMERA_LOOK_AT)
            return
        scene = self._scene_factory(client)
        with self._lock:
            gone = client.client_id not in self._server.get_clients()
            if not gone:
                session.scenes[client.client_id] = scene
                session.last_seen = time.monotonic()
            command, paused, speed = session.command, session.paused, session.speed
        if gone:
            return
        scene.set_speed(speed)
        _apply(scene, command)
        if paused:
            scene.pause()

    async def _disconnect(self, client: viser.ClientHandle) -> None:
        """As a client leaves, freeze its playback at once, then end it off viser's event loop.

        This runs on viser's event loop as soon as the client leaves: its connection is closed, so
        frames sent now would only warn."""
        with self._lock:
            scene = None
            for session in self._sessions.values():
                scene = session.scenes.pop(client.client_id, None)
                if scene is not None:
                    session.last_seen = time.monotonic()
                    break
        if scene is not None:
            scene.pause()
            await asyncio.get_running_loop().run_in_executor(None, scene.stop)


def _apply(scene: HandScene, command: ViewCommand) -> None:
    """Make one scene show a command."""
    if command.kind == "grasp":
        scene.show_grasp(command.grasps[0], command.object_id)
    elif command.kind == "sequence":
        scene.play(command.grasps, command.object_id, loop=command.loop)

