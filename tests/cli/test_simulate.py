"""`inhand experiment simulate`, `paper-ball` and `plan-orders`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import app
from tests.cli.runner import run, runner


def test_simulate_a_small_run(tmp_path: Path) -> None:
    curves, figure = tmp_path / "curves.json", tmp_path / "curves.png"
    done = runner.invoke(app, ["experiment", "simulate", "--budget", "5", "--seeds", "1",
                               "--subjects", "2", "--output", str(curves), "--png", str(figure)])
    assert done.exit_code == 0, done.output
    assert "ball: plan regret" in done.output and "expected-plan-change" in done.output
    document = json.loads(curves.read_text())
    assert document["settings"] | {"budget": 5, "seeds": 1, "subjects": 2} == \
        document["settings"]
    assert figure.read_bytes().startswith(b"\x89PNG")


def test_experiment_paper_ball(tmp_path: Path, database_url: str) -> None:
    output = tmp_path / "paper"
    done = runner.invoke(app, ["experiment", "paper-ball", "-o", str(output)])
    assert done.exit_code == 0, done.output
    assert "20 parent sets x 5 subjects = 100 recordings" in done.output
    for figure in ("fig8_entropy.png", "fig9_plans.png"):
        assert (output / figure).read_bytes().startswith(b"\x89PNG")
    document = json.loads((output / "paper_ball.json").read_text())
    # The 20 queried parent sets are the lab's 20 best queries under the initial policy.
    top = json.loads(run("demo", "next", "--object", "ball", "--top", "20", "--policy", "initial",
                         "--strategy", "entropy", "--json", database_url=database_url).output)
    queried = [(q["start"], q["goal"]) for q in document["queried"]]
    assert queried == [(q["start"], q["goal"]) for q in top]
    # Five subjects record each of them once, from its start to its goal.
    recordings = document["recordings"]
    for subject in ("S1", "S2", "S3", "S4", "S5"):
        mine = [r["sequence"] for r in recordings if r["subject"] == subject]
        assert sorted((s[0], s[-1]) for s in mine) == sorted(queried)
    # Every transition of every recording updates its parent set (state, the recording's goal).
    sequences = [r["sequence"] for r in recordings]
    walked = [(s[k], s[-1]) for s in sequences for k in range(len(s) - 1)]
    sets = {(c["start"], c["goal"]): c for c in document["parent_sets"]}
    assert {key for key, c in sets.items() if c["observations"]} == set(walked)
    assert sum(c["observations"] for c in sets.values()) == len(walked)
    modified = [c for c in sets.values() if c["observations"]]
    for c in sets.values():
        assert c["delta"] == pytest.approx(c["normalized_before"] - c["normalized_after"])
        assert (c["reason"] is not None) == (c["observations"] > 0 and c["delta"] < 0)
    summary = document["summary"]
    assert summary["modified"] == len(modified) > 20  # later steps change sets too (Fig. 8)
    assert summary["decreased"] == sum(c["delta"] > 0 for c in modified)
    assert summary["increased"] == sum(c["delta"] < 0 for c in modified)
    assert sum(summary["increased_by_reason"].values()) == summary["increased"]
    # Each changed plan keeps its start and goal and names its grasps.
    names = {g["id"]: g["name"] for g in json.loads(run(
        "lab", "taxonomy", "--json", database_url=database_url).output)["grasps"]}
    assert summary["plans_changed"] == len(document["plan_changes"]) > 0
    for change in document["plan_changes"]:
        before, after = change["before"], change["after"]
        assert before["grasps"] != after["grasps"]
        for plan in (before, after):
            assert (plan["grasps"][0], plan["grasps"][-1]) == (change["start"], change["goal"])
            assert plan["names"] == [names[g] for g in plan["grasps"]]


def test_experiment_plan_orders_counts_the_surest_first_sequences(database_url: str) -> None:
    result = run("experiment", "plan-orders", "--json", database_url=database_url)
    assert result.exit_code == 0, result.output
    orders = {c["order"]: c for c in json.loads(result.output)}
    assert set(orders) == {"policy", "success", "likelihood"}
    assert orders["success"]["surest"] == 1.0 and orders["policy"]["same_as_policy"] == 1.0
    assert orders["policy"]["triples"] == orders["likelihood"]["triples"] > 1000
    # The review's finding: the likeliest chain is often not the surest; the generation is.
    assert orders["likelihood"]["surest"] < orders["policy"]["surest"]
    text = run("experiment", "plan-orders", database_url=database_url).output
    assert "likelihood" in text and "with a plan" in text


def test_experiment_inference_scores_inferred_and_expert_p(tmp_path: Path) -> None:
    table = tmp_path / "inference.json"
    done = runner.invoke(app, ["experiment", "inference", "--object", "book", "--recordings", "0",
                               "--recordings", "30", "--seeds", "2", "--output", str(table)])
    assert done.exit_code == 0, done.output
    assert "book: 2 hidden p_true" in done.output and "success regret" in done.output
    document = json.loads(table.read_text())
    assert document["settings"] | {"object": "book", "recordings": [0, 30], "seeds": 2,
                                   "prior_strength": 60.0} == document["settings"]
    first, last = document["table"]
    # Without recordings the inferred p is the expert's.
    assert first["recordings"] == 0 and first["error_ratio"] == pytest.approx(1.0)
    assert last["recordings"] == 30
    assert 0 <= last["inferred_class_accuracy"] <= 1
    unknown = runner.invoke(app, ["experiment", "inference", "--object", "teapot"])
    assert unknown.exit_code == 2 and "unknown object 'teapot'" in unknown.output
