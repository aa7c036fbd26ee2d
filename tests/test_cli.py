"""The `inhand` command line: plan, queries, export, demo, db check."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
from sqlalchemy import update
from typer.testing import CliRunner

from app.cli import app
from app.db.engine import session_scope
from app.db.tables import CountRow
from app.services import graph as graph_service
from app.services.lab_state import lab_cache

runner = CliRunner()


def _run(*args: str, database_url: str):
    return runner.invoke(app, [*args, "--database-url", database_url])


def test_plan_json_matches_the_documented_shape(database_url: str) -> None:
    result = _run("plan", "--start", "22", "--goal", "29", "--object", "pen", "--k", "3",
                  "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    body = json.loads(result.output)
    assert (body["start"], body["goal"], body["object"], body["policy"], body["order"]) == (
        22, 29, "pen", "learned", "policy")
    assert len(body["sequences"]) == 3
    assert body["sequences"][0]["grasps"][0] == 22 and body["sequences"][0]["grasps"][-1] == 29
    assert set(body["sequences"][0]) == {"grasps", "policy_probability", "success_probability",
                                         "choice_score"}


def test_plan_order_option_gives_the_apis_answer(database_url: str, client) -> None:
    query = {"start": 24, "goal": 20, "object": "pen", "k": 3}
    for order in ("policy", "success", "likelihood"):
        result = _run("plan", "--start", "24", "--goal", "20", "--object", "pen", "--order",
                      order, "--json", database_url=database_url)
        assert result.exit_code == 0, result.output
        assert json.loads(result.output) == client.get(
            "/api/v1/plan", params={**query, "order": order}).json()
    refused = _run("plan", "--start", "24", "--goal", "20", "--object", "pen", "--order", "short",
                   database_url=database_url)
    assert refused.exit_code == 2 and "policy" in refused.output


def test_experiment_plan_orders_counts_the_surest_first_sequences(database_url: str) -> None:
    result = _run("experiment", "plan-orders", "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    orders = {c["order"]: c for c in json.loads(result.output)}
    assert set(orders) == {"policy", "success", "likelihood"}
    assert orders["success"]["surest"] == 1.0 and orders["policy"]["same_as_policy"] == 1.0
    assert orders["policy"]["triples"] == orders["likelihood"]["triples"] > 1000
    # The review's finding: the likeliest chain is often not the surest; the generation is.
    assert orders["likelihood"]["surest"] < orders["policy"]["surest"]
    text = _run("experiment", "plan-orders", database_url=database_url).output
    assert "likelihood" in text and "with a plan" in text


def test_plan_human_readable_names_the_grasps(database_url: str) -> None:
    result = _run("plan", "--start", "22", "--goal", "29", "--object", "pen",
                  database_url=database_url)
    assert result.exit_code == 0
    assert "Parallel Extension" in result.output and "Stick" in result.output


def test_plan_without_a_sequence_says_why_and_exits_1(database_url: str) -> None:
    result = _run("plan", "--start", "22", "--goal", "29", "--object", "ball",
                  database_url=database_url)
    assert result.exit_code == 1
    assert "impossible for the ball" in result.output


def test_unknown_grasp_or_object_exits_nonzero_listing_what_is_allowed(database_url: str) -> None:
    bad_grasp = _run("plan", "--start", "40", "--goal", "29", "--object", "pen",
                     database_url=database_url)
    assert bad_grasp.exit_code == 2 and "1-33" in bad_grasp.output
    bad_object = _run("plan", "--start", "22", "--goal", "29", "--object", "spoon",
                      database_url=database_url)
    assert bad_object.exit_code == 2 and "mug_handle" in bad_object.output
    queries = _run("queries", "--object", "spoon", database_url=database_url)
    assert queries.exit_code == 2


def test_queries_json_is_ranked(database_url: str) -> None:
    result = _run("queries", "--object", "ball", "--top", "5", "--json",
                  database_url=database_url)
    rows = json.loads(result.output)
    assert len(rows) == 5
    assert {"object", "start", "goal", "normalized_entropy", "entropy", "actions"} <= set(rows[0])
    values = [r["normalized_entropy"] for r in rows]
    assert values == sorted(values, reverse=True)


def test_export_formats(database_url: str, tmp_path: Path) -> None:
    for fmt in ("json", "csv", "npz"):
        target = tmp_path / f"policy.{fmt}"
        result = _run("export", "--format", fmt, "-o", str(target), database_url=database_url)
        assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / "policy.json").read_text())
    assert document["format"] == "inhand-policy"
    rows = list(csv.reader(io.StringIO((tmp_path / "policy.csv").read_text())))
    assert rows[0] == ["object", "state", "goal", "action", "q_initial", "count", "q_learned"]
    assert len(rows) - 1 == len(document["policy"])
    assert np.load(tmp_path / "policy.npz")["q_learned"].shape == (9, 33, 33, 33)


def test_demo_add_list_retract_and_check(database_url: str) -> None:
    added = _run("demo", "add", "--object", "ball", "--sequence", "24,14,27", "--subject", "S1",
                 "--json", database_url=database_url)
    assert added.exit_code == 0, added.output
    demo_id = json.loads(added.output)["id"]
    listing = _run("demo", "list", "--json", database_url=database_url)
    assert json.loads(listing.output)["total"] == 1
    assert _run("db", "check", database_url=database_url).exit_code == 0
    assert _run("demo", "retract", str(demo_id), database_url=database_url).exit_code == 0
    assert _run("demo", "retract", str(demo_id), database_url=database_url).exit_code == 2
    assert _run("db", "check", database_url=database_url).exit_code == 0


def test_db_check_reports_tampered_counts(database_url: str) -> None:
    _run("demo", "add", "--object", "ball", "--sequence", "24,14", "--subject", "S1",
         database_url=database_url)
    with session_scope(database_url, write=True) as session:
        session.execute(update(CountRow).values(count=5))
    result = _run("db", "check", database_url=database_url)
    assert result.exit_code == 1
    assert "stored 5, recount 1" in result.output


def test_demo_import_is_all_or_nothing_with_the_bad_line(database_url: str,
                                                         tmp_path: Path) -> None:
    good = tmp_path / "good.csv"
    good.write_text("object,sequence,subject\nball,24-14-27,S1\npen,22-29,S2\n")
    result = _run("demo", "import", str(good), database_url=database_url)
    assert result.exit_code == 0, result.output
    bad = tmp_path / "bad.csv"
    bad.write_text("object,sequence,subject\nball,24-14,S1\nball,24-99,S1\n")
    result = _run("demo", "import", str(bad), database_url=database_url)
    assert result.exit_code == 2
    assert "bad.csv:3" in result.output and "1-33" in result.output
    listing = json.loads(_run("demo", "list", "--json", database_url=database_url).output)
    assert listing["total"] == 2


def test_taxonomy_lists_grasps_and_objects(database_url: str) -> None:
    result = _run("taxonomy", "--json", database_url=database_url)
    body = json.loads(result.output)
    assert len(body["grasps"]) == 33 and len(body["objects"]) == 9
    assert body["grasps"][14]["palm_contact"] is False  # the Fixed Hook
    bottle = next(o for o in body["objects"] if o["id"] == "bottle")
    assert [p["name"] for p in bottle["parts"]] == ["body", "cap", "neck"]
    text = _run("taxonomy", database_url=database_url).output
    assert "part cap: 9,10,12,14,24,26,27,33" in text


def test_graph_prints_the_groups_and_draws_a_png(database_url: str, tmp_path: Path) -> None:
    target = tmp_path / "graph.png"
    result = _run("graph", "--png", str(target), "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    body = json.loads(result.output)
    found = graph_service.transition_graph(lab_cache(database_url).current())
    assert body == {"hubs": list(found.groups.hubs),
                    "groups": [list(g) for g in found.groups.groups], "edges": len(found.edges)}
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = _run("graph", database_url=database_url).output
    assert "no hubs" in text and "group A: 1 Large Diameter" in text  # seed_data/README.md
