"""What every command shares: `--json` prints the API's models, tables are aligned."""

from __future__ import annotations

import json

from app.cli.common import print_table, right
from tests.cli.runner import run


def test_json_output_is_the_api_answer(database_url: str, client) -> None:
    assert run("demo", "add", "--object", "ball", "--sequence", "24-14-27", "--subject", "S1",
               database_url=database_url).exit_code == 0
    assert run("robot", "add", "--object", "ball", "--from", "24", "--to", "14", "--success",
               database_url=database_url).exit_code == 0
    same = [
        ("plan --start 22 --goal 29 --object pen -k 3", "plan?start=22&goal=29&object=pen&k=3"),
        ("demo next --object ball --top 5", "queries?object=ball&limit=5"),
        ("lab graph", "graph"),
        ("demo list --limit 50", "demonstrations?limit=50"),
        ("robot list", "executions"),
        ("robot estimates", "robot/estimates"),
        ("lab progress --object ball", "progress?object=ball"),
        ("lab agreement --object ball --limit 20", "agreement?object=ball&limit=20"),
        ("token list", "tokens"),
    ]
    for command, path in same:
        printed = run(*command.split(), "--json", database_url=database_url)
        assert printed.exit_code == 0, (command, printed.output)
        assert json.loads(printed.output) == client.get(f"/api/v1/{path}").json(), command
    taxonomy = json.loads(run("lab", "taxonomy", "--json", database_url=database_url).output)
    assert taxonomy == {"grasps": client.get("/api/v1/grasps").json(),
                        "objects": client.get("/api/v1/objects").json()}


def test_tables_align_numbers_right_and_never_wrap(capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "20")  # a narrow terminal, or a pipe
    print_table(["object", right("demos")], [["mug_handle (by the handle)", 7], ["ball", 12]])
    header, rule, first, second = capsys.readouterr().out.splitlines()
    assert header.split() == ["object", "demos"] and set(rule) == {"─"}
    assert first == "mug_handle (by the handle)       7"
    assert second == "ball                            12"
