"""The learning-science commands: `inhand robot`, `progress`, `agreement`, `simulate` and
`experiment paper-ball`."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from app.cli import app

runner = CliRunner()


def _run(*args: str, database_url: str):
    return runner.invoke(app, [*args, "--database-url", database_url])


def test_robot_add_list_and_estimates(database_url: str) -> None:
    for outcome in ("--success", "--failure", "--failure"):
        done = _run("robot", "add", "--object", "ball", "--from", "13", "--to", "14", outcome,
                    database_url=database_url)
        assert done.exit_code == 0, done.output
    assert "execution 3: 13 -> 14 on ball, failure" in done.output
    added = _run("robot", "add", "--object", "pen", "--from", "7", "--to", "8", "--success",
                 "--json", database_url=database_url)
    assert json.loads(added.output) == {"id": 4, "object": "pen", "from": 7, "to": 8,
                                        "success": True}
    listed = _run("robot", "list", "--object", "ball", database_url=database_url)
    assert listed.exit_code == 0 and listed.output.startswith("3 execution(s)")
    assert json.loads(_run("robot", "list", "--json", database_url=database_url).output
                      )["total"] == 4
    table = _run("robot", "estimates", "--object", "ball", database_url=database_url)
    assert "1 transition(s) tried" in table.output and "0.800" in table.output
    (estimate,) = json.loads(_run("robot", "estimates", "--object", "ball", "--json",
                                  database_url=database_url).output)
    assert estimate["from"] == 13 and (estimate["successes"], estimate["failures"]) == (1, 2)
    assert estimate["p"] == (10 * 0.8 + 1) / 13
    plan = _run("plan", "--start", "13", "--goal", "14", "--object", "ball", "--policy", "robot",
                "--json", database_url=database_url)
    assert json.loads(plan.output)["sequences"][0]["success_probability"] == estimate["p"]


def test_robot_add_refuses_a_hold_and_unknown_grasps(database_url: str) -> None:
    hold = _run("robot", "add", "--object", "ball", "--from", "24", "--to", "24", "--success",
                database_url=database_url)
    assert hold.exit_code == 2 and "to:" in hold.output
    unknown = _run("robot", "add", "--object", "ball", "--from", "99", "--to", "24",
                   "--failure", database_url=database_url)
    assert unknown.exit_code == 2 and "from: unknown grasp 99" in unknown.output
    assert json.loads(_run("robot", "list", "--json", database_url=database_url).output
                      )["total"] == 0


def test_progress_and_agreement(database_url: str) -> None:
    for sequence, subject in (("24,14", "S1"), ("24,13,14", "S2")):
        done = _run("demo", "add", "--object", "ball", "--sequence", sequence, "--subject",
                    subject, database_url=database_url)
        assert done.exit_code == 0, done.output
    text = _run("progress", "--object", "ball", database_url=database_url)
    assert text.exit_code == 0, text.output
    assert "ball: 2 demonstration(s) by 2 subject(s); keep recording" in text.output
    assert "most disputed 24 -> goal 14 (2 subjects" in text.output
    (ball,) = json.loads(_run("progress", "--object", "ball", "--threshold", "1", "--json",
                              database_url=database_url).output)
    assert ball["stopping"]["stop"] is True and ball["stopping"]["threshold"] == 1.0
    every = json.loads(_run("progress", "--json", database_url=database_url).output)
    assert len(every) == 9
    bad = _run("progress", "--threshold", "-1", database_url=database_url)
    assert bad.exit_code == 2 and "threshold" in bad.output
    table = _run("agreement", "--object", "ball", database_url=database_url)
    assert table.exit_code == 0
    assert "2 subject(s), 1 parent set(s) demonstrated by two or more" in table.output
    report = json.loads(_run("agreement", "--object", "ball", "--json",
                             database_url=database_url).output)
    assert [(p["start"], p["goal"], p["subjects"]) for p in report["parent_sets"]] == [
        (24, 14, 2)]
    assert _run("agreement", "--object", "cat", database_url=database_url).exit_code == 2


def test_simulate_a_small_run(tmp_path: Path) -> None:
    curves, figure = tmp_path / "curves.json", tmp_path / "curves.png"
    done = runner.invoke(app, ["simulate", "--budget", "5", "--seeds", "1", "--subjects", "2",
                               "--json", str(curves), "--png", str(figure)])
    assert done.exit_code == 0, done.output
    assert "ball: KL(target || prior)" in done.output and "entropy" in done.output
    document = json.loads(curves.read_text())
    assert document["settings"] | {"budget": 5, "seeds": 1, "subjects": 2} == \
        document["settings"]
    assert figure.read_bytes().startswith(b"\x89PNG")


def test_experiment_paper_ball(tmp_path: Path) -> None:
    output = tmp_path / "paper"
    done = runner.invoke(app, ["experiment", "paper-ball", "-o", str(output)])
    assert done.exit_code == 0, done.output
    assert "20 parent sets x 5 subjects = 100 recordings" in done.output
    assert json.loads((output / "paper_ball.json").read_text())
    for figure in ("fig8_entropy.png", "fig9_plans.png"):
        assert (output / figure).read_bytes().startswith(b"\x89PNG")
