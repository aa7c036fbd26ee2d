"""Two server processes on one database: what one accepts, the other serves on its next request
(each compares the stored revision with its cached model's, lab_cache.py)."""

from __future__ import annotations

import httpx
import pytest

from tests.conftest import make_token
from tests.server import running_server

API = "/api/v1"
PLAN = {"start": 11, "goal": 27, "object": "ball", "k": 3}


def _view(http: httpx.Client) -> dict[str, object]:
    """What a robot planner and a recording station read: plan, queries and the export."""
    plan = http.get(f"{API}/plan", params=PLAN)
    queries = http.get(f"{API}/queries", params={"object": "ball", "limit": 5000})
    export = http.get(f"{API}/policy/export", params={"format": "json"})
    for response in (plan, queries, export):
        assert response.status_code == 200, response.text
    demonstrations = {(q["start"], q["goal"]): q["demonstrations"] for q in queries.json()}
    document = export.json()
    counts = {(r["state"], r["goal"], r["action"]): r["count"]
              for r in document["policy"] if r["object"] == "ball" and r["count"]}
    return {"plan": plan.json()["sequences"], "demonstrations": demonstrations,
            "counts": counts, "revision": document["revision"], "export": export.content}


@pytest.mark.slow
def test_a_write_on_one_server_is_served_by_the_other_on_its_next_request(
    database_url: str,
) -> None:
    token = make_token(database_url, "operator")
    headers = {"Authorization": f"Bearer {token}"}
    with running_server(database_url) as first, running_server(database_url) as second, \
            httpx.Client(base_url=first.base_url, headers=headers, timeout=30) as a, \
            httpx.Client(base_url=second.base_url, headers=headers, timeout=30) as b:
        before = _view(b)  # the second server now caches the model at this revision
        assert _view(a)["export"] == before["export"]
        alternative = before["plan"][1]["grasps"]

        recorded = a.post(f"{API}/demonstrations", json={
            "object": "ball", "sequence": alternative, "subject": "S1"})
        assert recorded.status_code == 201, recorded.text
        after = _view(b)
        assert after["revision"] == before["revision"] + 1
        assert after["demonstrations"][(11, 27)] == before["demonstrations"][(11, 27)] + 1
        assert after["counts"][(11, 27, alternative[1])] == 1
        assert after["plan"] != before["plan"]
        assert after["export"] == _view(a)["export"]

        for k in range(30):  # enough evidence to make the alternative the best plan
            response = b.post(f"{API}/demonstrations", json={
                "object": "ball", "sequence": alternative, "subject": f"S{k + 2}"})
            assert response.status_code == 201, response.text
        seen_by_a = _view(a)
        assert seen_by_a["plan"][0]["grasps"] == alternative
        assert seen_by_a["counts"][(11, 27, alternative[1])] == 31

        retracted = b.delete(f"{API}/demonstrations/{recorded.json()['id']}")
        assert retracted.status_code == 200, retracted.text
        assert _view(a)["counts"][(11, 27, alternative[1])] == 30
        assert _view(a)["export"] == _view(b)["export"]
