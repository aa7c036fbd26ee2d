"""`inhand plan`, `demo next`, `lab export`, `lab taxonomy` and `lab graph`."""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np
from fastapi.testclient import TestClient

from app.services import graph as graph_service
from app.services.lab.cache import lab_cache
from tests.cli.runner import run


def test_plan_json_matches_the_documented_shape(database_url: str) -> None:
    result = run("plan", "--start", "22", "--goal", "29", "--object", "pen", "-k", "3",
                 "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    body = json.loads(result.output)
    assert (body["start"], body["goal"], body["object"], body["policy"], body["order"]) == (
        22, 29, "pen", "learned", "policy")
    assert len(body["sequences"]) == 3
    assert body["sequences"][0]["grasps"][0] == 22 and body["sequences"][0]["grasps"][-1] == 29
    assert set(body["sequences"][0]) == {"grasps", "parts", "policy_probability",
                                         "success_probability", "choice_score"}
    assert set(body["sequences"][0]["parts"]) == {"barrel"}


def test_plan_order_option_gives_the_apis_answer(database_url: str, client: TestClient) -> None:
    query = {"start": 24, "goal": 20, "object": "pen", "k": 3}
    for order in ("policy", "success", "likelihood"):
        result = run("plan", "--start", "24", "--goal", "20", "--object", "pen", "--order",
                     order, "--json", database_url=database_url)
        assert result.exit_code == 0, result.output
        assert json.loads(result.output) == client.get(
            "/api/v1/plan", params={**query, "order": order}).json()
    refused = run("plan", "--start", "24", "--goal", "20", "--object", "pen", "--order", "short",
                  database_url=database_url)
    assert refused.exit_code == 2 and "policy" in refused.output


def test_plan_human_readable_names_the_grasps(database_url: str) -> None:
    result = run("plan", "--start", "22", "--goal", "29", "--object", "pen",
                 database_url=database_url)
    assert result.exit_code == 0
    assert "Parallel Extension" in result.output and "Stick" in result.output


def test_plan_without_a_sequence_says_why_and_exits_1(database_url: str) -> None:
    result = run("plan", "--start", "22", "--goal", "29", "--object", "ball",
                 database_url=database_url)
    assert result.exit_code == 1
    assert "impossible for the ball" in result.output


def test_unknown_grasp_or_object_exits_nonzero_listing_what_is_allowed(database_url: str) -> None:
    bad_grasp = run("plan", "--start", "40", "--goal", "29", "--object", "pen",
                    database_url=database_url)
    assert bad_grasp.exit_code == 2 and "1-33" in bad_grasp.output
    bad_object = run("plan", "--start", "22", "--goal", "29", "--object", "spoon",
                     database_url=database_url)
    assert bad_object.exit_code == 2 and "mug_handle" in bad_object.output
    queries = run("demo", "next", "--object", "spoon", database_url=database_url)
    assert queries.exit_code == 2


def test_queries_json_is_ranked(database_url: str) -> None:
    result = run("demo", "next", "--object", "ball", "--top", "5", "--json",
                 database_url=database_url)
    rows = json.loads(result.output)
    assert len(rows) == 5
    assert {"object", "start", "goal", "strategy", "score", "normalized_entropy", "entropy",
            "actions"} <= set(rows[0])
    values = [r["score"] for r in rows]
    assert values == sorted(values, reverse=True)


def test_export_formats(database_url: str, tmp_path: Path) -> None:
    for fmt in ("json", "csv", "npz"):
        target = tmp_path / f"policy.{fmt}"
        result = run("lab", "export", "--format", fmt, "-o", str(target), database_url=database_url)
        assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / "policy.json").read_text())
    assert document["format"] == "inhand-policy"
    rows = list(csv.reader(io.StringIO((tmp_path / "policy.csv").read_text())))
    assert rows[0] == ["object", "state", "goal", "action", "q_initial", "count", "q_learned"]
    assert len(rows) - 1 == len(document["policy"])
    assert np.load(tmp_path / "policy.npz")["q_learned"].shape == (9, 33, 33, 33)


def test_taxonomy_lists_grasps_and_objects(database_url: str) -> None:
    result = run("lab", "taxonomy", "--json", database_url=database_url)
    body = json.loads(result.output)
    assert len(body["grasps"]) == 33 and len(body["objects"]) == 9
    assert body["grasps"][14]["palm_contact"] is False  # the Fixed Hook
    bottle = next(o for o in body["objects"] if o["id"] == "bottle")
    assert [p["name"] for p in bottle["parts"]] == ["body", "neck and cap"]
    text = run("lab", "taxonomy", database_url=database_url).output
    assert re.search(r"^bottle +neck and cap +2,7,8,9,14,27,31 +body *$", text, re.MULTILINE)
    assert re.search(r"^mug_body +rim +6,7,8,9,14,33 +body, top *$", text, re.MULTILINE)


def test_graph_prints_the_groups_and_draws_a_png(database_url: str, tmp_path: Path) -> None:
    target = tmp_path / "graph.png"
    result = run("lab", "graph", "--png", str(target), "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    found = graph_service.transition_graph(lab_cache(database_url).current())
    assert json.loads(result.output) == found.model_dump(mode="json", by_alias=True)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = run("lab", "graph", database_url=database_url).output
    assert "no hubs" in text and "group A: 1 Large Diameter" in text  # seed_data/README.md


def test_settings_show_and_change_the_query_strategy(database_url: str) -> None:
    shown = run("lab", "settings", database_url=database_url)
    assert shown.exit_code == 0 and "query_strategy: expected-plan-change-ahead" in shown.output
    changed = run("lab", "settings", "--query-strategy", "entropy", "--json",
                  database_url=database_url)
    assert changed.exit_code == 0 and json.loads(changed.output)["query_strategy"] == "entropy"
    ranked = json.loads(run("demo", "next", "--object", "ball", "--top", "3", "--json",
                            database_url=database_url).output)
    assert [q["strategy"] for q in ranked] == ["entropy"] * 3
    refused = run("lab", "settings", "--query-strategy", "random", database_url=database_url)
    assert refused.exit_code == 2 and "must be one of entropy" in refused.output
    assert "query_strategy: entropy" in run("lab", "settings", database_url=database_url).output
