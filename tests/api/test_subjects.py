"""The Record page's subject picker: recent subjects first, with the lab's session target."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from tests.api.lab import record

API = "/api/v1"


def test_recent_subjects_come_most_recent_first_with_their_standing_count(client):
    assert client.get(f"{API}/subjects").json() == {"session_target": 20, "recent": []}
    record(client, [24, 14, 27], "S1", times=2)
    record(client, [24, 14, 27], "S2")
    (retracted,) = record(client, [24, 27], "S3")
    client.delete(f"{API}/demonstrations/{retracted}")
    record(client, [24, 27], "S1")
    recent = client.get(f"{API}/subjects").json()["recent"]
    assert [(s["subject"], s["demonstrations"]) for s in recent] == [
        ("S1", 3), ("S3", 0), ("S2", 1)]
    assert [s["subject"] for s in
            client.get(f"{API}/subjects", params={"limit": 1}).json()["recent"]] == ["S1"]
    assert client.get(f"{API}/subjects", params={"limit": 0}).status_code == 422


def test_subjects_need_a_token_and_the_target_is_the_labs_setting(database_url, admin_token):
    settings = Settings(database_url=database_url, viewer_port=0, session_target=5)
    with TestClient(create_app(settings)) as client:
        assert client.get(f"{API}/subjects").status_code == 401
        client.headers["Authorization"] = f"Bearer {admin_token}"
        assert client.get(f"{API}/subjects").json()["session_target"] == 5
