"""Skipping a query with a reason: stored, token-checked, listed, exported, and read as
evidence that a transition is hard."""

from __future__ import annotations

import csv
import io

from fastapi.testclient import TestClient
from sqlalchemy import select

from app.db.engine import session_scope
from app.db.tables import QueryClaimRow, QuerySkipRow, WriteLogRow

API = "/api/v1"


def skip(client: TestClient, subject: str, reason: str = "could_not_do_it", *,
         start: int = 24, goal: int = 27, notes: str = "", object_id: str = "ball") -> dict:
    response = client.post(f"{API}/queries/skips", json={
        "object": object_id, "start": start, "goal": goal, "subject": subject,
        "reason": reason, "notes": notes})
    assert response.status_code == 201, response.text
    return response.json()


def test_a_skip_is_stored_with_its_token_and_the_next_claim_is_another_query(client,
                                                                          database_url):
    claimed = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
    stored = skip(client, "S1", start=claimed["start"], goal=claimed["goal"])
    assert stored["reason"] == "could_not_do_it" and stored["subject"] == "S1"
    assert stored["operator"] == "test-admin"
    following = client.post(f"{API}/queries/claim", json={"object": "ball"}).json()["query"]
    assert (following["start"], following["goal"]) != (claimed["start"], claimed["goal"])
    with session_scope(database_url) as session:
        assert len(session.scalars(select(QueryClaimRow)).all()) == 2
        (row,) = session.scalars(select(QuerySkipRow)).all()
        assert row.token_id is not None
        assert [e.action for e in session.scalars(select(WriteLogRow))][-1] == "query.skip"


def test_bad_skips_name_the_field_and_store_nothing(client, database_url):
    cases = [
        ({"reason": "bored"}, "reason"),
        ({"reason": "could_not_do_it", "subject": " "}, "subject"),
        ({"reason": "dropped_object", "subject": ""}, "subject"),
        ({"reason": "other", "notes": ""}, "notes"),
        ({"reason": "other", "notes": "x", "goal": 24}, "goal"),
        ({"reason": "other", "notes": "x", "start": 99}, "start"),
        ({"reason": "other", "notes": "x", "object": "anvil"}, "object"),
    ]
    for change, field in cases:
        body = {"object": "ball", "start": 24, "goal": 27, "subject": "S1", **change}
        response = client.post(f"{API}/queries/skips", json=body)
        assert response.status_code == 422, (change, response.text)
        assert response.json()["detail"][0]["loc"][-1] == field, change
    with session_scope(database_url) as session:
        assert session.scalars(select(QuerySkipRow)).all() == []


def test_other_needs_no_subject_but_says_why(client):
    stored = skip(client, "", "other", notes="fire alarm")
    assert stored["subject"] == "" and stored["notes"] == "fire alarm"


def test_skips_are_listed_newest_first_filtered_and_need_a_token(client, anonymous_client):
    skip(client, "S1")
    skip(client, "s2", "dropped_object")
    skip(client, "T3", object_id="pen", start=22, goal=29)
    page = client.get(f"{API}/queries/skips").json()
    assert page["total"] == 3 and [s["subject"] for s in page["items"]] == ["T3", "s2", "S1"]
    only = client.get(f"{API}/queries/skips", params={"subject_prefix": "S"}).json()
    assert [s["subject"] for s in only["items"]] == ["s2", "S1"]
    assert client.get(f"{API}/queries/skips", params={
        "created_before": "2000-01-01T00:00:00"}).json()["total"] == 0
    assert client.get(f"{API}/queries/skips", params={
        "created_from": "2000-01-01T00:00:00"}).json()["total"] == 3
    dropped = client.get(f"{API}/queries/skips", params={"reason": "dropped_object"}).json()
    assert [s["subject"] for s in dropped["items"]] == ["s2"]
    assert client.get(f"{API}/queries/skips", params={"reason": "x"}).status_code == 422
    client.headers.pop("Authorization")
    assert client.get(f"{API}/queries/skips").status_code == 401
    assert client.get(f"{API}/queries/skips/export.csv").status_code == 401


def test_the_export_lists_every_skip_oldest_first(client):
    skip(client, "S1")
    skip(client, "S2", "other", notes="said, \"later\"")
    response = client.get(f"{API}/queries/skips/export.csv", params={"object": "ball"})
    assert response.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert [(r["subject"], r["reason"], r["notes"]) for r in rows] == [
        ("S1", "could_not_do_it", ""), ("S2", "other", 'said, "later"')]
    assert rows[0]["start"] == "24" and rows[0]["goal"] == "27" and rows[0]["object"] == "ball"


def test_skip_text_a_spreadsheet_would_run_is_quoted_in_the_export(client):
    skip(client, "=S1", "other", notes="@SUM(1)")
    response = client.get(f"{API}/queries/skips/export.csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert [(r["subject"], r["notes"]) for r in rows] == [("'=S1", "'@SUM(1)")]


def test_a_query_several_subjects_could_not_do_is_hard(client, anonymous_client):
    skip(client, "S1")
    skip(client, "S1")  # the same subject again is not more evidence
    assert client.get(f"{API}/queries/hard").json() == []
    skip(client, "S2", "dropped_object")  # dropping is no evidence of difficulty
    assert client.get(f"{API}/queries/hard").json() == []
    skip(client, "S2")
    client.headers.pop("Authorization")
    (hard,) = client.get(f"{API}/queries/hard", params={"object": "ball"}).json()
    assert (hard["object"], hard["start"], hard["goal"]) == ("ball", 24, 27)
    assert (hard["subjects"], hard["skips"]) == (2, 3)
    assert hard["last_at"].endswith(("+00:00", "Z"))
    assert "subject" not in hard  # open to read: it names nobody
    assert client.get(f"{API}/queries/hard", params={"object": "pen"}).json() == []
    assert len(client.get(f"{API}/queries/hard", params={"min_subjects": 1}).json()) == 1
