"""Moving a lab between databases.

A consistent SQLite file backup, and a dump of every table as JSON lines that loads into any empty
migrated database (SQLite or PostgreSQL).

Dump format `inhand-dump`, version 1, one JSON object per line:
  {"format": "inhand-dump", "version": 1, "alembic_revision": ..., "tables": [...]}
  {"table": "grasps", "row": {"id": 1, ...}}          (tables in foreign-key order)
  {"end": true, "rows": {"grasps": 33, ...}}           (so a truncated file is refused)
Datetimes are ISO 8601 in UTC; every other value is the column's JSON value.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any

from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Column, Connection, DateTime, Table, func, make_url, select, text
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.engine import normalize_url, session_scope
from app.db.migrate import alembic_config, upgrade
from app.db.tables import Base
from app.errors import Conflict, InvalidInput

DUMP_FORMAT = "inhand-dump"
DUMP_VERSION = 1
#: Rows per INSERT while loading.
LOAD_BATCH = 1000


@dataclass(frozen=True, slots=True)
class BackupResult:
    """Where a backup went and how big it is."""

    source: Path
    target: Path
    bytes: int


@dataclass(frozen=True, slots=True)
class TransferResult:
    """Rows dumped or loaded per table, at one Alembic revision."""

    alembic_revision: str
    rows: dict[str, int]


def sqlite_path(database_url: str) -> Path:
    """The file of a SQLite URL; refuse any other database (or an in-memory one)."""
    url = make_url(normalize_url(database_url))
    if url.get_backend_name() != "sqlite":
        raise InvalidInput(
            f"backup copies SQLite files; {url.get_backend_name()} databases are backed up with "
            "`inhand db dump` (or the server's own tools, e.g. pg_dump)", ("database_url",))
    if not url.database or url.database == ":memory:":
        raise InvalidInput("an in-memory SQLite database has no file to back up",
                           ("database_url",))
    return Path(url.database)


def check_new_file(target: Path) -> None:
    """Refuse to overwrite a file, or to write into a directory that does not exist."""
    if target.exists():
        raise Conflict(f"{target} exists; choose a new file", ("file",))
    if not target.parent.is_dir():
        raise InvalidInput(f"no directory {target.parent}", ("file",))


def backup_sqlite(database_url: str, target: Path) -> BackupResult:
    """Copy a live SQLite database to `target` with SQLite's online backup API.

    One consistent state, however many writers are at work; the copy is a single self-contained
    file.
    """
    source = sqlite_path(database_url)
    if not source.is_file():
        raise InvalidInput(f"no SQLite database at {source}", ("database_url",))
    check_new_file(target)
    partial = target.with_name(f".{target.name}.partial")
    partial.unlink(missing_ok=True)
    reader = sqlite3.connect(source)
    writer = sqlite3.connect(partial)
    try:
        reader.backup(writer)  # all pages in one step: a single read transaction, one snapshot
        writer.execute("PRAGMA journal_mode=DELETE")  # no -wal file beside the copy
        status = writer.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        writer.close()
        reader.close()
    if status != "ok":
        partial.unlink()
        raise Conflict(f"the copy fails SQLite's integrity check: {status}", ("file",))
    os.replace(partial, target)
    return BackupResult(source=source, target=target, bytes=target.stat().st_size)


def _revision(connection: Connection) -> str:
    return MigrationContext.configure(connection).get_current_revision() or ""


def _is_datetime(column: Column[Any]) -> bool:
    """Whether a column holds datetimes (a DateTime, or a type decorating one)."""
    return isinstance(getattr(column.type, "impl", column.type), DateTime)


def _encode(table: Table, row: dict[str, Any]) -> dict[str, Any]:
    """A row with its datetimes as ISO strings in UTC (SQLite hands them back naive)."""
    encoded = dict(row)
    for column in table.columns:
        value = encoded[column.name]
        if _is_datetime(column) and value is not None:
            aware = value.astimezone(UTC) if value.tzinfo else value.replace(tzinfo=UTC)
            encoded[column.name] = aware.isoformat()
    return encoded


def _decode(table: Table, row: dict[str, Any], line: int) -> dict[str, Any]:
    """A dumped row ready to insert; unknown or missing columns are refused."""
    names = {c.name for c in table.columns}
    if set(row) != names:
        extra, missing = sorted(set(row) - names), sorted(names - set(row))
        raise InvalidInput(f"line {line}: {table.name} row has columns {extra} unknown here "
                           f"and lacks {missing}", ("file", line))
    decoded = dict(row)
    for column in table.columns:
        value = decoded[column.name]
        if _is_datetime(column) and value is not None:
            decoded[column.name] = datetime.fromisoformat(value)
    return decoded


def dump_lines(session: Session) -> Iterator[str]:
    """The whole lab as JSON lines (format in the module docstring), read in one snapshot."""
    connection = session.connection()
    tables = Base.metadata.sorted_tables
    yield json.dumps({"format": DUMP_FORMAT, "version": DUMP_VERSION,
                      "alembic_revision": _revision(connection),
                      "dumped_at": datetime.now(UTC).isoformat(),
                      "tables": [t.name for t in tables]})
    rows: dict[str, int] = {}
    for table in tables:
        rows[table.name] = 0
        query = select(table).order_by(*table.primary_key.columns)
        for row in connection.execute(query.execution_options(yield_per=LOAD_BATCH)).mappings():
            yield json.dumps({"table": table.name, "row": _encode(table, dict(row))},
                             ensure_ascii=False)
            rows[table.name] += 1
    yield json.dumps({"end": True, "rows": rows})


def _head(database_url: str) -> str:
    """The newest Alembic revision this version of inhand knows."""
    return ScriptDirectory.from_config(alembic_config(database_url)).get_current_head() or ""


def dump(database_url: str, out: IO[str]) -> TransferResult:
    """Write the lab at `database_url` to `out` as JSON lines.

    Return what was written. The database must be at this version's schema (its tables are the
    ones dumped).
    """
    first = last = ""
    with session_scope(database_url, snapshot=True) as session:
        revision, head = _revision(session.connection()), _head(database_url)
        if revision != head:
            raise InvalidInput(f"the database is at schema revision {revision or 'none'!r}, "
                               f"this inhand's at {head!r}: run `inhand db upgrade` first",
                               ("database_url",))
        for line in dump_lines(session):
            out.write(line + "\n")
            first, last = first or line, line
    return TransferResult(alembic_revision=json.loads(first)["alembic_revision"],
                          rows=json.loads(last)["rows"])


def _parse(lines: Iterable[str]) -> Iterator[tuple[int, dict[str, Any]]]:
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise InvalidInput(f"line {number} is not JSON: {error.msg}",
                               ("file", number)) from None
        if not isinstance(record, dict):
            raise InvalidInput(f"line {number} is not a JSON object", ("file", number))
        yield number, record


def _check_header(header: dict[str, Any], head: str) -> list[str]:
    if header.get("format") != DUMP_FORMAT or header.get("version") != DUMP_VERSION:
        raise InvalidInput(f"not an {DUMP_FORMAT} version {DUMP_VERSION} file (first line "
                           f"says format {header.get('format')!r}, version "
                           f"{header.get('version')!r})", ("file", 1))
    if header.get("alembic_revision") != head:
        raise InvalidInput(
            f"the dump's schema is at revision {header.get('alembic_revision')!r}, this inhand's "
            f"at {head!r}: run `inhand db upgrade` on the source database and dump it again "
            "(or load with the inhand version that wrote it)", ("file", 1))
    return list(header.get("tables", []))


def _non_empty_tables(connection: Connection) -> list[str]:
    return [t.name for t in Base.metadata.sorted_tables
            if connection.scalar(select(func.count()).select_from(t))]


def _reset_sequences(connection: Connection) -> None:
    """Move PostgreSQL's id sequences past the loaded ids (SQLite uses max(rowid) + 1)."""
    if connection.dialect.name != "postgresql":
        return
    for table in Base.metadata.sorted_tables:
        column = table.autoincrement_column
        if column is None:
            continue
        connection.execute(text(
            f"SELECT setval(pg_get_serial_sequence('{table.name}', '{column.name}'), "
            f"coalesce(max({column.name}), 1), max({column.name}) IS NOT NULL) FROM {table.name}"))


def _insert(connection: Connection, table: Table | None, batch: list[dict[str, Any]]) -> None:
    """Insert a batch of one table's rows; a constraint the rows break is the file's fault."""
    if table is None or not batch:
        return
    try:
        connection.execute(table.insert(), batch)
    except IntegrityError as error:
        reason = str(error.orig).splitlines()[0]
        raise InvalidInput(f"the {table.name} rows break a constraint: {reason}",
                           ("file", table.name)) from None


def load(database_url: str, lines: Iterable[str]) -> TransferResult:
    """Migrate the database at `database_url` to head and fill it from a dump, in one transaction.

    It refuses a database that holds any row. A process that caches the lab's model must drop it
    after (`LabCache.clear`).
    """
    upgrade(database_url)
    head = _head(database_url)
    tables = {t.name: t for t in Base.metadata.sorted_tables}
    records = _parse(lines)
    with session_scope(database_url, write=True) as session:
        connection = session.connection()
        occupied = _non_empty_tables(connection)
        if occupied:
            raise Conflict(f"the database is not empty ({', '.join(occupied)} hold rows); load "
                           "into a new database (`inhand db load` migrates it)", ("database_url",))
        first = next(records, None)
        if first is None:
            raise InvalidInput("the file is empty", ("file",))
        order = _check_header(first[1], head)
        unknown = sorted(set(order) - set(tables))
        if unknown:
            raise InvalidInput(f"tables {unknown} do not exist here", ("file", 1))
        rows = {name: 0 for name in order}
        batch: list[dict[str, Any]] = []
        batch_table: Table | None = None
        end: dict[str, Any] | None = None
        for number, record in records:
            if end is not None:
                raise InvalidInput(f"line {number} follows the end line", ("file", number))
            if record.get("end") is True:
                end = record
                continue
            table = tables.get(record.get("table", ""))
            if table is None or table.name not in rows or not isinstance(record.get("row"), dict):
                raise InvalidInput(f"line {number} is not a row of a known table",
                                   ("file", number))
            if table is not batch_table or len(batch) >= LOAD_BATCH:
                _insert(connection, batch_table, batch)
                batch, batch_table = [], table
            batch.append(_decode(table, record["row"], number))
            rows[table.name] += 1
        _insert(connection, batch_table, batch)
        if end is None:
            raise InvalidInput("the file ends before its end line: it is truncated", ("file",))
        if end.get("rows") != rows:
            raise InvalidInput(f"the end line counts {end.get('rows')} rows, the file holds "
                               f"{rows}", ("file",))
        _reset_sequences(connection)
    return TransferResult(alembic_revision=head, rows=rows)
