"""The 3D hand: a view per browser session (viser, beside the API) and grasp thumbnails."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Request
from fastapi.responses import FileResponse, HTMLResponse

from app.api.contract import error_responses
from app.api.deps import SnapshotDep
from app.api.schemas import (
    CameraCommand,
    GraspPath,
    ObjectFilter,
    PlaySequence,
    ShowGrasp,
    SpeedCommand,
    StepCommand,
)
from app.api.strict_json import StrictJsonRoute
from app.services import viewer
from app.services.viewer import ViewerInfo, ViewerSessionCreated, ViewStatusPublic
from app.viewer.sessions import ViewerHub, embedded_client_page
from app.viewer.thumbnail_cache import ThumbnailCache

router = APIRouter(tags=["viewer"], route_class=StrictJsonRoute)
#: The embedded viser client (outside /api/v1, beside the pages).
client_router = APIRouter(include_in_schema=False)
EMBED_STYLESHEET = "/css/viewer-embed.css"


def get_hub(request: Request) -> ViewerHub | None:
    """The app's viewer hub, None when it runs without the viewer."""
    return request.app.state.viewer


def get_thumbnails(request: Request) -> ThumbnailCache:
    """The app's thumbnail cache."""
    return request.app.state.thumbnails


HubDep = Annotated[ViewerHub | None, Depends(get_hub)]
ThumbnailsDep = Annotated[ThumbnailCache, Depends(get_thumbnails)]
#: Every session operation: 404 for an unknown session, or when the viewer is off.
_NO_VIEWER_OR_SESSION = error_responses(404)
SessionId = Annotated[str, Path(pattern=r"^[A-Za-z0-9_-]{1,64}$",
                                description="id from POST /viewer/sessions")]


@router.get("/viewer", response_model=ViewerInfo)
def viewer_info(hub: HubDep) -> ViewerInfo:
    """Whether the 3D viewer runs, and the port of its websocket."""
    return viewer.info(hub)


@router.post("/viewer/sessions", response_model=ViewerSessionCreated, status_code=201,
             responses=_NO_VIEWER_OR_SESSION)
def create_viewer_session(hub: HubDep) -> ViewerSessionCreated:
    """A new view of the hand; embed /viewer/client/?websocket=ws://HOST:PORT/?sid=SESSION."""
    return viewer.create_session(hub)


@router.get("/viewer/sessions/{session}", response_model=ViewStatusPublic,
            responses=_NO_VIEWER_OR_SESSION)
def viewer_session(session: SessionId, hub: HubDep) -> ViewStatusPublic:
    """What the session shows, how many views are connected, how far playback is."""
    return viewer.status(hub, session)


@router.post("/viewer/sessions/{session}/show", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def show_grasp(session: SessionId, body: ShowGrasp, hub: HubDep,
         snapshot: SnapshotDep) -> ViewStatusPublic:
    """Show one grasp, with the object in the hand."""
    return viewer.show(snapshot, hub, session=session, grasp=body.grasp, object_id=body.object)


@router.post("/viewer/sessions/{session}/play", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def play_sequence(session: SessionId, body: PlaySequence, hub: HubDep,
         snapshot: SnapshotDep) -> ViewStatusPublic:
    """Play a grasp sequence by interpolating joint angles from grasp to grasp."""
    return viewer.play(snapshot, hub, session=session, grasps=body.grasps,
                       object_id=body.object, loop=body.loop)


@router.post("/viewer/sessions/{session}/pause", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def pause_playback(session: SessionId, hub: HubDep) -> ViewStatusPublic:
    """Pause playback."""
    return viewer.pause(hub, session)


@router.post("/viewer/sessions/{session}/resume", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def resume_playback(session: SessionId, hub: HubDep) -> ViewStatusPublic:
    """Resume playback."""
    return viewer.resume(hub, session)


@router.post("/viewer/sessions/{session}/step", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def step_playback(session: SessionId, body: StepCommand, hub: HubDep) -> ViewStatusPublic:
    """Pause and go to the next (1) or previous (-1) grasp of the sequence."""
    return viewer.step(hub, session, body.direction)


@router.post("/viewer/sessions/{session}/camera", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def frame_camera(session: SessionId, body: CameraCommand, hub: HubDep) -> ViewStatusPublic:
    """Frame the camera on the hand and the object from a view: reset, palm, side or top."""
    return viewer.look(hub, session, body.view)


@router.post("/viewer/sessions/{session}/speed", response_model=ViewStatusPublic,
             responses=_NO_VIEWER_OR_SESSION)
def set_speed(session: SessionId, body: SpeedCommand, hub: HubDep) -> ViewStatusPublic:
    """Set the playback speed (0.25 to 4; 1 holds each grasp 0.8 s and moves in 1 s)."""
    return viewer.set_speed(hub, session, body.speed)


@router.get("/grasps/{grasp_id}/thumbnail.png", response_class=FileResponse,
            responses={200: {"content": {"image/png": {"schema": {
                "type": "string", "format": "binary"}}}}})
def grasp_thumbnail(
    grasp_id: GraspPath, snapshot: SnapshotDep, thumbnails: ThumbnailsDep,
    object: ObjectFilter = None,
) -> FileResponse:
    """A PNG of the grasp on the project's hand model (rendered once, then cached)."""
    path = viewer.thumbnail(snapshot, thumbnails, grasp=grasp_id, object_id=object)
    return FileResponse(path, media_type="image/png",
                        headers={"Cache-Control": "public, max-age=86400"})


@client_router.get("/viewer/client/", response_class=HTMLResponse)
def embedded_client() -> HTMLResponse:
    """viser's web client, with the stylesheet that trims it for the pages' 3D view."""
    return HTMLResponse(embedded_client_page(EMBED_STYLESHEET))
