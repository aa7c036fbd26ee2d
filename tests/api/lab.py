"""Recording demonstrations and reading the ball's progress through the API, for the tests."""

from __future__ import annotations

from fastapi.testclient import TestClient

API = "/api/v1"


def record(client: TestClient, sequence: list[int], subject: str, *, object_id: str = "ball",
           times: int = 1) -> list[int]:
    """POST the demonstration `times` times (each must be a 201); the new ids."""
    ids = []
    for _ in range(times):
        response = client.post(f"{API}/demonstrations", json={
            "object": object_id, "sequence": sequence, "subject": subject})
        assert response.status_code == 201, response.text
        ids.append(response.json()["id"])
    return ids


def ball_progress(client: TestClient, **params: object) -> dict:
    """GET /progress of the ball (its one entry)."""
    response = client.get(f"{API}/progress", params={"object": "ball", **params})
    assert response.status_code == 200, response.text
    (found,) = response.json()
    return found
