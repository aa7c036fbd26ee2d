"""`inhand demo add|list|retract|import`."""

from __future__ import annotations

import json
from pathlib import Path

from tests.cli.runner import run


def test_demo_add_list_retract_and_check(database_url: str) -> None:
    added = run("demo", "add", "--object", "ball", "--sequence", "24-14-27", "--subject", "S1",
                "--json", database_url=database_url)
    assert added.exit_code == 0, added.output
    demo_id = json.loads(added.output)["id"]
    listing = run("demo", "list", "--json", database_url=database_url)
    assert json.loads(listing.output)["total"] == 1
    assert run("db", "check", database_url=database_url).exit_code == 0
    assert run("demo", "retract", str(demo_id), database_url=database_url).exit_code == 0
    assert run("demo", "retract", str(demo_id), database_url=database_url).exit_code == 2
    assert run("db", "check", database_url=database_url).exit_code == 0


def test_demo_import_is_all_or_nothing_with_the_bad_line(database_url: str,
                                                         tmp_path: Path) -> None:
    good = tmp_path / "good.csv"
    good.write_text("object,sequence,subject\nball,24-14-27,S1\npen,22-29,S2\n")
    result = run("demo", "import", str(good), database_url=database_url)
    assert result.exit_code == 0, result.output
    bad = tmp_path / "bad.csv"
    bad.write_text("object,sequence,subject\nball,24-14,S1\nball,24-99,S1\n")
    result = run("demo", "import", str(bad), database_url=database_url)
    assert result.exit_code == 2
    assert "bad.csv:3" in result.output and "1-33" in result.output
    listing = json.loads(run("demo", "list", "--json", database_url=database_url).output)
    assert listing["total"] == 2


def test_a_sequence_is_written_the_same_way_in_demo_add_as_in_demo_import(
        database_url: str) -> None:
    commas = run("demo", "add", "--object", "ball", "--sequence", "24,14,27", "--subject", "S1",
                 database_url=database_url)
    assert commas.exit_code == 2
    assert "error: sequence: sequence '24,14,27' is not grasp numbers joined by '-'" in \
        commas.output
    listing = json.loads(run("demo", "list", "--json", database_url=database_url).output)
    assert listing["total"] == 0


def test_demo_import_reads_back_the_quoted_cells_of_the_lab_download(database_url: str,
                                                                      tmp_path: Path) -> None:
    exported = tmp_path / "download.csv"
    exported.write_text("object,sequence,subject,notes\nball,24-14-27,'=S1,'-slipped\n")
    assert run("demo", "import", str(exported), database_url=database_url).exit_code == 0
    listing = json.loads(run("demo", "list", "--json", database_url=database_url).output)
    assert [(d["subject"], d["notes"]) for d in listing["items"]] == [("=S1", "-slipped")]
