"""GET /demonstrations/export.csv and the date filters of GET /demonstrations."""

from __future__ import annotations

import csv
import io
from datetime import UTC, datetime, timedelta, timezone

from fastapi.testclient import TestClient

API = "/api/v1"


def _record(client: TestClient, subject: str, obj: str = "ball", notes: str = "") -> int:
    response = client.post(f"{API}/demonstrations", json={
        "object": obj, "sequence": [24, 14, 27], "subject": subject, "notes": notes})
    assert response.status_code == 201, response.text
    return int(response.json()["id"])


def _rows(client: TestClient, **params: object) -> list[dict[str, str]]:
    response = client.get(f"{API}/demonstrations/export.csv", params=params)
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith("text/csv")
    assert "attachment" in response.headers["content-disposition"]
    return list(csv.DictReader(io.StringIO(response.text)))


def test_the_log_downloads_oldest_first_with_filters(client: TestClient) -> None:
    first = _record(client, "S1", notes='=cmd, "quoted"\nsecond line')
    second = _record(client, "S2", obj="pen")
    assert client.delete(f"{API}/demonstrations/{first}").status_code == 200
    rows = _rows(client)
    assert [int(r["id"]) for r in rows] == [first, second]
    assert rows[0]["sequence"] == "24-14-27" and rows[0]["object"] == "ball"
    assert rows[0]["notes"] == "'=cmd, \"quoted\"\nsecond line" and rows[0]["retracted_at"]
    assert rows[1]["retracted_at"] == ""
    assert [r["id"] for r in _rows(client, include_retracted=False)] == [str(second)]
    assert [r["subject"] for r in _rows(client, object="pen")] == ["S2"]
    assert [r["subject"] for r in _rows(client, subject="S1")] == ["S1"]


def test_text_a_spreadsheet_would_run_is_quoted_in_the_download(client: TestClient) -> None:
    _record(client, '=HYPERLINK("http://x","y")', notes="+cmd|calc")
    _record(client, "@S2", notes="-slipped")
    rows = _rows(client)
    assert [(r["subject"], r["notes"]) for r in rows] == [
        ("'=HYPERLINK(\"http://x\",\"y\")", "'+cmd|calc"), ("'@S2", "'-slipped")]
    assert rows[0]["sequence"] == "24-14-27"


def test_the_log_downloads_as_json_with_the_same_filters(client: TestClient) -> None:
    first = _record(client, "S1", notes="=kept as typed")
    second = _record(client, "S2", obj="pen")
    response = client.get(f"{API}/demonstrations/export.json")
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith("application/json")
    assert 'filename="inhand-demonstrations-' in response.headers["content-disposition"]
    records = response.json()
    assert [r["id"] for r in records] == [first, second]  # oldest first
    listed = client.get(f"{API}/demonstrations", params={"object": "ball"}).json()["items"]
    assert records[0] == listed[0] and records[0]["sequence"] == [24, 14, 27]
    assert records[0]["notes"] == "=kept as typed"  # JSON runs nothing: no quoting
    pen = client.get(f"{API}/demonstrations/export.json", params={"object": "pen"}).json()
    assert [r["id"] for r in pen] == [second]
    bad = client.get(f"{API}/demonstrations/export.json", params={"object": "spoon"})
    assert bad.status_code == 422 and "object" in bad.text


def test_date_filters_on_the_list_and_the_download(client: TestClient) -> None:
    _record(client, "S1")
    now = datetime.now(UTC)
    hour = timedelta(hours=1)
    window = {"created_from": (now - hour).isoformat(), "created_before": (now + hour).isoformat()}
    assert client.get(f"{API}/demonstrations", params=window).json()["total"] == 1
    assert len(_rows(client, **window)) == 1
    later = {"created_from": (now + hour).isoformat()}
    assert client.get(f"{API}/demonstrations", params=later).json()["total"] == 0
    assert _rows(client, **later) == []
    # An offset is honoured; naive times are UTC.
    east = timezone(timedelta(hours=5))
    assert client.get(f"{API}/demonstrations", params={
        "created_from": (now - hour).astimezone(east).isoformat()}).json()["total"] == 1
    naive = (now - hour).replace(tzinfo=None).isoformat()
    assert client.get(f"{API}/demonstrations", params={"created_before": naive}).json()[
        "total"] == 0
    assert client.get(f"{API}/demonstrations", params={"created_from": naive}).json()[
        "total"] == 1


def test_the_download_needs_a_token(anonymous_client: TestClient) -> None:
    assert anonymous_client.get(f"{API}/demonstrations/export.csv").status_code == 401


def test_bad_dates_name_the_field(client: TestClient) -> None:
    response = client.get(f"{API}/demonstrations/export.csv", params={"created_from": "soon"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["query", "created_from"]


def test_subject_prefix_matches_the_start_in_any_case(client: TestClient) -> None:
    for subject in ("Alice-1", "alice-2", "ALICE_3", "Bob", "xalice", "100%_A", "100x_A"):
        _record(client, subject)

    def listed(prefix: str) -> set[str]:
        page = client.get(f"{API}/demonstrations", params={"subject_prefix": prefix}).json()
        return {item["subject"] for item in page["items"]}

    assert listed("alice") == {"Alice-1", "alice-2", "ALICE_3"}
    assert listed("ALICE-") == {"Alice-1", "alice-2"}
    # % and _ are text, not wildcards.
    assert listed("100%") == {"100%_A"} and listed("100%_") == {"100%_A"}
    assert listed("alice_") == {"ALICE_3"}
    assert listed("zed") == set()
    assert {r["subject"] for r in _rows(client, subject_prefix="b")} == {"Bob"}
    # The exact filter stays exact.
    exact = client.get(f"{API}/demonstrations", params={"subject": "alice-2"}).json()
    assert [item["subject"] for item in exact["items"]] == ["alice-2"]
