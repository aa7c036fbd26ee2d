"""`inhand robot add|list|estimates`, `progress` and `agreement`."""

from __future__ import annotations

import json

from tests.cli.runner import run


def test_robot_add_list_and_estimates(database_url: str) -> None:
    for outcome in ("--success", "--failure", "--failure"):
        done = run("robot", "add", "--object", "ball", "--from", "13", "--to", "14", outcome,
                   database_url=database_url)
        assert done.exit_code == 0, done.output
    assert "execution 3: 13 -> 14 on ball, failure" in done.output
    added = run("robot", "add", "--object", "pen", "--from", "7", "--to", "8", "--success",
                "--json", database_url=database_url)
    execution = json.loads(added.output)  # the API's ExecutionPublic
    assert execution.pop("created_at").endswith("Z")
    assert execution == {"id": 4, "object": "pen", "from": 7, "to": 8, "success": True,
                         "notes": ""}
    listed = run("robot", "list", "--object", "ball", database_url=database_url)
    assert listed.exit_code == 0 and listed.output.startswith("3 execution(s)")
    assert json.loads(run("robot", "list", "--json", database_url=database_url).output
                      )["total"] == 4
    table = run("robot", "estimates", "--object", "ball", database_url=database_url)
    assert "1 transition(s) tried" in table.output and "0.800" in table.output
    (estimate,) = json.loads(run("robot", "estimates", "--object", "ball", "--json",
                                 database_url=database_url).output)
    assert estimate["from"] == 13 and (estimate["successes"], estimate["failures"]) == (1, 2)
    assert estimate["p"] == (10 * 0.8 + 1) / 13
    plan = run("plan", "--start", "13", "--goal", "14", "--object", "ball", "--policy", "robot",
               "--json", database_url=database_url)
    assert json.loads(plan.output)["sequences"][0]["success_probability"] == estimate["p"]


def test_robot_add_refuses_a_hold_and_unknown_grasps(database_url: str) -> None:
    hold = run("robot", "add", "--object", "ball", "--from", "24", "--to", "24", "--success",
               database_url=database_url)
    assert hold.exit_code == 2 and "to:" in hold.output
    unknown = run("robot", "add", "--object", "ball", "--from", "99", "--to", "24",
                  "--failure", database_url=database_url)
    assert unknown.exit_code == 2 and "from: unknown grasp 99" in unknown.output
    assert json.loads(run("robot", "list", "--json", database_url=database_url).output
                      )["total"] == 0


def test_progress_and_agreement(database_url: str) -> None:
    for sequence, subject in (("24-14", "S1"), ("24-13-14", "S2")):
        done = run("demo", "add", "--object", "ball", "--sequence", sequence, "--subject",
                   subject, database_url=database_url)
        assert done.exit_code == 0, done.output
    text = run("lab", "progress", "--object", "ball", database_url=database_url)
    assert text.exit_code == 0, text.output
    assert "ball: 2 demonstration(s) by 2 subject(s); keep recording" in text.output
    assert "fewer than 200 recordings so far: the plans cannot have settled" in text.output
    settled = run("lab", "progress", "--object", "ball", "--window", "1", "--most-changed", "1",
                  database_url=database_url)
    assert "STOP recording" in settled.output
    assert "the last 1 recordings changed" in settled.output
    assert "most disputed 24 -> goal 14 (2 subjects" in text.output
    (ball,) = json.loads(run("lab", "progress", "--object", "ball", "--threshold", "1", "--json",
                             database_url=database_url).output)
    assert ball["stopping"]["plan_changes_below_threshold"] is True
    assert ball["stopping"]["threshold"] == 1.0
    every = json.loads(run("lab", "progress", "--json", database_url=database_url).output)
    assert len(every) == 9
    bad = run("lab", "progress", "--threshold", "-1", database_url=database_url)
    assert bad.exit_code == 2 and "threshold" in bad.output
    table = run("lab", "agreement", "--object", "ball", database_url=database_url)
    assert table.exit_code == 0
    assert "2 subject(s), 1 parent set(s) demonstrated by two or more" in table.output
    report = json.loads(run("lab", "agreement", "--object", "ball", "--json",
                            database_url=database_url).output)
    assert [(p["start"], p["goal"], p["subjects"]) for p in report["parent_sets"]] == [
        (24, 14, 2)]
    assert run("lab", "agreement", "--object", "cat", database_url=database_url).exit_code == 2
