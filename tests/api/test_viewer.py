"""The viewer API: sessions, commands on a connected view, thumbnails, the embedded client."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from PIL import Image

from app.config import Settings
from app.main import create_app
from tests.viewer.clients import free_port, viser_client, wait_for

API = "/api/v1"


@pytest.fixture
def viewer_client(database_url: str, tmp_path: Path) -> Iterator[TestClient]:
    settings = Settings(database_url=database_url, viewer_port=free_port(),
                        cache_dir=tmp_path / "cache")
    with TestClient(create_app(settings)) as client:
        yield client


def test_viewer_is_off_with_port_zero(client: TestClient) -> None:
    """A permanent configuration: 404 with the reason (a 503 would invite retries)."""
    assert client.get(f"{API}/viewer").json() == {"enabled": False, "port": None, "sessions": 0}
    for method, path, body in [("post", "/viewer/sessions", None),
                               ("get", "/viewer/sessions/s1", None),
                               ("post", "/viewer/sessions/s1/show", {"grasp": 24}),
                               ("post", "/viewer/sessions/s1/play", {"grasps": [24, 14]}),
                               ("post", "/viewer/sessions/s1/pause", None),
                               ("post", "/viewer/sessions/s1/resume", None),
                               ("post", "/viewer/sessions/s1/step", {"direction": 1})]:
        response = client.request(method, f"{API}{path}", json=body)
        assert response.status_code == 404, path
        assert "--viewer-port 0" in response.json()["detail"][0]["msg"], path


def test_a_session_follows_its_commands(viewer_client: TestClient) -> None:
    info = viewer_client.get(f"{API}/viewer").json()
    assert info["enabled"] and info["port"] > 0
    created = viewer_client.post(f"{API}/viewer/sessions")
    assert created.status_code == 201
    session, port = created.json()["session"], created.json()["port"]
    assert port == info["port"]
    url = f"{API}/viewer/sessions/{session}"
    shown = viewer_client.post(f"{url}/show", json={"grasp": 22, "object": "ball"}).json()
    assert shown["command"] == {"kind": "grasp", "grasps": [22], "object": "ball", "loop": False}
    with viser_client(port, f"?sid={session}"):
        wait_for(lambda: viewer_client.get(url).json()["clients"] == 1)
        played = viewer_client.post(f"{url}/play", json={"grasps": [22, 24, 29],
                                                         "object": "ball", "loop": True})
        assert played.status_code == 200 and played.json()["command"]["kind"] == "sequence"
        paused = viewer_client.post(f"{url}/pause").json()
        assert paused["paused"] and not paused["playing"]
        stepped = viewer_client.post(f"{url}/step", json={"direction": 1}).json()
        assert stepped["grasp_position"] == int(stepped["grasp_position"])
        assert viewer_client.post(f"{url}/resume").json()["playing"]
        viewer_client.post(f"{url}/pause")
        assert viewer_client.post(f"{url}/speed", json={"speed": 0.5}).json()["speed"] == 0.5
        assert viewer_client.post(f"{url}/camera", json={"view": "top"}).status_code == 200


@pytest.mark.parametrize(("path", "body", "field"), [
    ("show", {"grasp": 34}, "grasp"),
    ("show", {"grasp": 1, "object": "spoon"}, "object"),
    ("play", {"grasps": []}, "grasps"),
    ("play", {"grasps": [1, 99]}, "grasps"),
    ("step", {"direction": 2}, "direction"),
    ("camera", {"view": "front"}, "view"),
    ("speed", {"speed": 10}, "speed"),
    ("speed", {"speed": "fast"}, "speed"),
    ("speed", {"speed": True}, "speed"),
    ("speed", {"speed": "1.5"}, "speed"),
    ("step", {"direction": True}, "direction"),
    ("step", {"direction": "1"}, "direction"),
    ("play", {"grasps": [22], "loop": 1}, "loop"),
])
def test_bad_commands_name_their_field(
    viewer_client: TestClient, path: str, body: dict, field: str
) -> None:
    session = viewer_client.post(f"{API}/viewer/sessions").json()["session"]
    response = viewer_client.post(f"{API}/viewer/sessions/{session}/{path}", json=body)
    assert response.status_code == 422
    assert field in response.json()["detail"][0]["loc"]


def test_unknown_sessions_are_404(viewer_client: TestClient) -> None:
    response = viewer_client.post(f"{API}/viewer/sessions/nosuchsession/show", json={"grasp": 1})
    assert response.status_code == 404
    assert response.json()["detail"][0]["loc"] == ["path", "session"]
    assert viewer_client.get(f"{API}/viewer/sessions/bad%20id").status_code == 422


def test_thumbnails_are_rendered_once(database_url: str, tmp_path: Path) -> None:
    settings = Settings(database_url=database_url, viewer_port=0, cache_dir=tmp_path / "cache")
    with TestClient(create_app(settings)) as client:
        _check_thumbnails(client, tmp_path)
    assert len(list((tmp_path / "cache" / "thumbnails").glob("*/grasp_24_pen.png"))) == 1


def _check_thumbnails(client: TestClient, tmp_path: Path) -> None:
    first = client.get(f"{API}/grasps/24/thumbnail.png", params={"object": "pen"})
    assert first.status_code == 200 and first.headers["content-type"] == "image/png"
    again = client.get(f"{API}/grasps/24/thumbnail.png", params={"object": "pen"})
    assert again.content == first.content
    path = tmp_path / "thumb.png"
    path.write_bytes(first.content)
    with Image.open(path) as image:
        assert image.size == (192, 192)
        assert np.asarray(image.convert("L"), dtype=float).std() > 20
    assert client.get(f"{API}/grasps/34/thumbnail.png").status_code == 422
    assert client.get(f"{API}/grasps/1/thumbnail.png?object=spoon").status_code == 422


def test_the_pages_and_the_viser_client_are_served(client: TestClient) -> None:
    home = client.get("/")
    assert home.status_code == 200 and "text/html" in home.headers["content-type"]
    embedded = client.get("/viewer/client/", params={"websocket": "ws://127.0.0.1:1/?sid=a"})
    assert embedded.status_code == 200 and "Viser" in embedded.text
    # Trimmed for the pages: viser's notice and panel hidden by the lab's own stylesheet.
    link = '<link rel="stylesheet" href="/css/viewer-embed.css"></head>'
    assert link in embedded.text
    style = client.get("/css/viewer-embed.css")
    assert style.status_code == 200
    assert "#webgl-software-rendering" in style.text and "floating-panel" in style.text
