"""inhand db backup / dump / load: a lab moves between SQLite and PostgreSQL unchanged."""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import func, select

from app.cli import app as cli
from app.db.engine import get_engine, session_scope
from app.db.migrate import upgrade
from app.db.tables import Base, DemonstrationRow
from app.db.transfer import backup_sqlite, dump, load
from app.errors import Conflict, InvalidInput
from app.seed import load_seed
from app.services import transitions
from app.services.auth import create_token
from app.services.export import export_json
from app.services.lab import hyperparameters
from app.services.lab.cache import lab_cache
from app.services.recording import demonstrations
from app.services.recording.integrity import count_differences
from app.services.setup import prepare_database
from tests.cli.runner import runner
from tests.postgres import TEST_DATABASE_URL, empty_postgres_database


@pytest.fixture
def empty_postgres_url() -> Iterator[str]:
    """A PostgreSQL database without tables (the suite's server)."""
    if not TEST_DATABASE_URL:
        pytest.skip("moving a lab to PostgreSQL needs INHAND_TEST_DATABASE_URL")
    yield from empty_postgres_database(TEST_DATABASE_URL)


def _record(url: str, sequence: list[int], obj: str = "ball", subject: str = "S1",
            notes: str = "") -> int:
    cache = lab_cache(url)
    with session_scope(url, write=True) as session:
        return demonstrations.record(session=session, cache=cache,
                                     recording=demonstrations.Recording(object_id=obj,
                                     sequence=sequence, subject=subject, notes=notes)).id


def _lab_with_history(path: Path) -> str:
    """A SQLite lab with demonstrations, a retraction, expert overrides and a token."""
    url = f"sqlite:///{path}"
    prepare_database(url)
    cache = lab_cache(url)
    for k, sequence in enumerate([[24, 14, 27], [24, 14], [22, 29], [24, 27]]):
        _record(url, sequence, subject=f"S{k} ü—漢字", notes="'; DROP TABLE counts; --")
    _record(url, [22, 24, 29], obj="pen", subject="<script>alert(1)</script>")
    retracted = _record(url, [24, 27])
    with session_scope(url, write=True) as session:
        demonstrations.retract(session=session, cache=cache, demonstration_id=retracted)
        transitions.set_override(session=session, cache=cache, from_grasp=24, to_grasp=27,
                                 transition_class="complex", object_id="ball", reason="slips")
        hyperparameters.set_prior_strength(session=session, cache=cache, object_id="pen",
                                           prior_strength=12.5, state=22, goal=29)
        hyperparameters.update(session=session, p_complex=0.3)
        create_token(session, name="station-1", role="operator")
    return url


def _export(url: str) -> bytes:
    return export_json(lab_cache(url).current())


def _rows(dump_file: Path) -> list[str]:
    """The dump's row lines (the header carries the time of the dump)."""
    return dump_file.read_text(encoding="utf-8").splitlines()[1:]


def _cli(*args: str) -> str:
    result = runner.invoke(cli, list(args))
    assert result.exit_code == 0, result.output
    return result.output


def _move(source: str, target: str, dump_file: Path) -> None:
    _cli("db", "dump", str(dump_file), "--database-url", source)
    _cli("db", "load", str(dump_file), "--database-url", target)
    assert "counts agree" in _cli("db", "check", "--database-url", target)


def test_sqlite_to_postgresql_and_back_keeps_the_policy_and_the_log(
    tmp_path: Path, empty_postgres_url: str
) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    back = f"sqlite:///{tmp_path / 'back.db'}"
    _move(source, empty_postgres_url, tmp_path / "to_pg.jsonl")
    _move(empty_postgres_url, back, tmp_path / "to_sqlite.jsonl")
    assert _export(empty_postgres_url) == _export(source)
    assert _export(back) == _export(source)
    assert _rows(tmp_path / "to_sqlite.jsonl") == _rows(tmp_path / "to_pg.jsonl")
    # PostgreSQL's id sequences were moved past the loaded rows, so the lab goes on recording
    new_id = _record(empty_postgres_url, [24, 14, 27])
    assert new_id == 7
    assert json.loads(_export(empty_postgres_url))["revision"] == json.loads(
        _export(source))["revision"] + 1


def test_sqlite_to_sqlite_copy_is_row_for_row_identical(tmp_path: Path) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    target = f"sqlite:///{tmp_path / 'target.db'}"
    _move(source, target, tmp_path / "first.jsonl")
    _cli("db", "dump", str(tmp_path / "second.jsonl"), "--database-url", target)
    assert _rows(tmp_path / "second.jsonl") == _rows(tmp_path / "first.jsonl")
    assert _export(target) == _export(source)


def test_dump_lists_every_table_in_foreign_key_order(tmp_path: Path) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    with (tmp_path / "lab.jsonl").open("w", encoding="utf-8") as out:
        result = dump(source, out)
    lines = (tmp_path / "lab.jsonl").read_text(encoding="utf-8").splitlines()
    header, end = json.loads(lines[0]), json.loads(lines[-1])
    assert header["format"] == "inhand-dump" and header["version"] == 1
    assert header["alembic_revision"] == result.alembic_revision
    assert header["tables"] == [t.name for t in Base.metadata.sorted_tables]
    assert end == {"end": True, "rows": result.rows}
    assert result.rows["demonstrations"] == 6 and result.rows["api_tokens"] == 1
    assert result.rows["object_parts"] == sum(
        len(part.grasps) for o in load_seed().objects for part in o.parts)
    seen = [json.loads(line)["table"] for line in lines[1:-1]]
    assert seen == sorted(seen, key=header["tables"].index)


def test_load_refuses_a_database_that_holds_rows(tmp_path: Path, database_url: str) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    with (tmp_path / "lab.jsonl").open("w", encoding="utf-8") as out:
        dump(source, out)
    with pytest.raises(Conflict, match="not empty"):
        load(database_url, (tmp_path / "lab.jsonl").read_text(encoding="utf-8").splitlines())
    result = runner.invoke(cli, ["db", "load", str(tmp_path / "lab.jsonl"),
                                 "--database-url", database_url])
    assert result.exit_code == 2 and "not empty" in result.output


@pytest.mark.parametrize(("damage", "message"), [
    (lambda lines: lines[:-1], "truncated"),
    (lambda lines: lines[:-2] + lines[-1:], "end line counts"),
    (lambda lines: [lines[0].replace('"inhand-dump"', '"other"')] + lines[1:], "not an inhand"),
    (lambda lines: [json.dumps({**json.loads(lines[0]), "alembic_revision": "0ld"})]
     + lines[1:], "revision '0ld'"),
    (lambda lines: lines[:1] + ["{not json"] + lines[1:], "line 2 is not JSON"),
    (lambda lines: lines[:1] + [json.dumps({"table": "nope", "row": {}})] + lines[1:],
     "line 2 is not a row"),
    (lambda lines: lines[:1] + [json.dumps({"table": "grasps", "row": {"id": 1}})] + lines[1:],
     "line 2: grasps row"),
    (lambda lines: lines[:1] + lines[1:2] + lines[1:], "constraint"),
    (lambda lines: [], "empty"),
])
def test_load_refuses_a_damaged_dump_and_stores_nothing(tmp_path: Path, damage, message) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    with (tmp_path / "lab.jsonl").open("w", encoding="utf-8") as out:
        dump(source, out)
    lines = damage((tmp_path / "lab.jsonl").read_text(encoding="utf-8").splitlines())
    target = f"sqlite:///{tmp_path / 'target.db'}"
    with pytest.raises(InvalidInput, match=message):
        load(target, lines)
    with session_scope(target) as session:
        assert all(session.scalar(select(func.count()).select_from(t)) == 0
                   for t in Base.metadata.sorted_tables)


def test_backup_refuses_other_databases_and_existing_files(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="SQLite"):
        backup_sqlite("postgresql+psycopg://postgres@127.0.0.1:5432/test", tmp_path / "x.db")
    with pytest.raises(InvalidInput, match="no SQLite database"):
        backup_sqlite(f"sqlite:///{tmp_path / 'missing.db'}", tmp_path / "x.db")
    assert not (tmp_path / "missing.db").exists()
    source = _lab_with_history(tmp_path / "source.db")
    (tmp_path / "taken.db").write_bytes(b"mine")
    result = runner.invoke(cli, ["db", "backup", str(tmp_path / "taken.db"),
                                 "--database-url", source])
    assert result.exit_code == 2 and "exists" in result.output
    assert (tmp_path / "taken.db").read_bytes() == b"mine"


def _demonstrations_in(path: Path) -> tuple[int, list]:
    """How many demonstrations a backup holds and whether its counts agree with them."""
    url = f"sqlite:///{path}"
    with session_scope(url) as session:
        total = session.scalar(select(func.count()).select_from(DemonstrationRow)) or 0
        differences = count_differences(session)
    get_engine(url).dispose()
    return total, differences


def test_backup_skips_an_uncommitted_write(tmp_path: Path) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    cache = lab_cache(source)
    with session_scope(source, write=True) as session:  # holds the write lock meanwhile
        demonstrations.record(session=session, cache=cache,
                              recording=demonstrations.Recording(object_id="ball",
                              sequence=[24, 14, 27], subject="S9"))
        session.flush()
        result = runner.invoke(cli, ["db", "backup", str(tmp_path / "copy.db"),
                                     "--database-url", source])
    assert result.exit_code == 0, result.output
    assert not Path(f"{tmp_path / 'copy.db'}-wal").exists()
    copy = sqlite3.connect(tmp_path / "copy.db")
    assert copy.execute("PRAGMA journal_mode").fetchone() == ("delete",)  # one file holds it all
    copy.close()
    assert _demonstrations_in(tmp_path / "copy.db") == (6, [])


def test_backups_taken_while_another_connection_writes_are_each_consistent(
    tmp_path: Path,
) -> None:
    source = _lab_with_history(tmp_path / "source.db")
    written = 40
    done = threading.Event()

    def station() -> None:
        try:
            for k in range(written):
                _record(source, [24, 14, 27] if k % 2 else [22, 29], subject=f"W{k}")
        finally:
            done.set()

    writer = threading.Thread(target=station)
    writer.start()
    totals = []
    while not done.is_set() or not totals:
        copy = tmp_path / f"copy{len(totals)}.db"
        backup_sqlite(source, copy)
        total, differences = _demonstrations_in(copy)
        assert differences == []
        totals.append(total)
    writer.join()
    backup_sqlite(source, tmp_path / "final.db")
    assert _demonstrations_in(tmp_path / "final.db") == (6 + written, [])
    assert totals == sorted(totals) and all(6 <= t <= 6 + written for t in totals)


def test_dump_refuses_a_database_behind_the_schema(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'old.db'}"
    upgrade(url, "d73346b6ad20")  # the first schema
    result = runner.invoke(cli, ["db", "dump", str(tmp_path / "old.jsonl"), "--database-url", url])
    assert result.exit_code == 2 and "inhand db upgrade" in result.output
    assert list(tmp_path.glob("*.jsonl*")) == list(tmp_path.glob(".*.partial")) == []
