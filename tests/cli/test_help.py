"""`inhand --help` and every command's: a value's name beside an option, never a type tag, and
one whole line per command in each list of commands."""

from __future__ import annotations

import re
from collections.abc import Iterator

import typer
from typer.core import TyperGroup
from typer.testing import CliRunner

from app.cli import app

#: The width of a common terminal: the summaries must fit it whole.
TERMINAL = {"COLUMNS": "80"}


def _paths(command: object, path: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    """The path of every group and command below `command`, itself first."""
    yield path
    if isinstance(command, TyperGroup):
        for name, sub in command.commands.items():
            yield from _paths(sub, (*path, name))


def _help(path: tuple[str, ...]) -> str:
    shown = CliRunner().invoke(app, [*path, "--help"], env=TERMINAL)
    assert shown.exit_code == 0, (path, shown.output)
    return shown.output


def _section(text: str, title: str) -> list[str]:
    """The lines of one section ("Options:", "Commands:") of a help text."""
    lines = text.splitlines()
    if f"{title}:" not in lines:
        return []
    start = lines.index(f"{title}:") + 1
    end = next((k for k in range(start, len(lines)) if not lines[k].startswith(" ")),
               len(lines))
    return lines[start:end]


def test_options_show_the_name_of_their_value_not_its_type() -> None:
    root = typer.main.get_command(app)
    paths = list(_paths(root))
    assert ("plan",) in paths and ("demo", "add") in paths
    for path in paths:
        text = _help(path)
        for title in ("Options", "Arguments"):
            # A row's term (options and their value) stands at two spaces; help text deeper.
            terms = [re.split(r"\s{2,}", line.strip())[0]
                     for line in _section(text, title) if re.match(r"^  \S", line)]
            assert terms or title == "Arguments", path  # --help at least
            tagged = [term for term in terms if "<" in term]
            assert not tagged, (path, tagged)
            # typer names an option after a metavar that spells its parameter (--PORT PORT)
            shouting = [term for term in terms if re.match(r"--[A-Z]", term)]
            assert not shouting, (path, shouting)
    assert "--start GRASP" in _help(("plan",)) and "-k N" in _help(("plan",))


def test_each_list_of_commands_gives_one_whole_line_per_command() -> None:
    root = typer.main.get_command(app)
    groups = [path for path in _paths(root)
              if isinstance(_command(root, path), TyperGroup)]
    assert len(groups) == 10  # inhand and its nine groups
    for path in groups:
        group = _command(root, path)
        rows = _section(_help(path), "Commands")
        assert [row.split()[0] for row in rows] == list(group.commands), (path, rows)
        assert not [row for row in rows if row.endswith("...")], (path, rows)


def test_the_top_level_names_what_a_user_comes_to_do() -> None:
    rows = _section(_help(()), "Commands")
    assert [row.split()[0] for row in rows] == [
        "serve", "plan", "lab", "demo", "robot", "glove", "experiment", "figure", "viewer", "db",
        "token"]
    assert "--version" in _help(())


def _command(root: object, path: tuple[str, ...]) -> object:
    for name in path:
        root = root.commands[name]  # type: ignore[attr-defined]
    return root
