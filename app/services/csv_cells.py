"""CSV files a spreadsheet can open safely: text cells that would run as formulas are quoted.

A spreadsheet reads a cell beginning with `=`, `+`, `-` or `@` (and, in some programs, a tab or a
carriage return before one) as a formula, so a subject typed as `=HYPERLINK(...)` would run when
the lab's download is opened (OWASP's "CSV injection"). Such text cells get a leading `'`, which
spreadsheets show as text and hide; numbers are written as they are, negative ones included.
`restore` undoes the quoting when a file the lab wrote is read back.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
TEXT_MARK = "'"


def neutralise(cell: object) -> object:
    """Given a cell, return it with TEXT_MARK in front if it is text a spreadsheet would run."""
    if isinstance(cell, str) and cell.startswith(FORMULA_STARTS):
        return TEXT_MARK + cell
    return cell


def restore(text: str) -> str:
    """Given a cell read from a file the lab wrote, return the text as it was typed."""
    if text.startswith(TEXT_MARK) and text[1:].startswith(FORMULA_STARTS):
        return text[1:]
    return text


def csv_bytes(header: Sequence[str], rows: Iterable[Sequence[object]]) -> bytes:
    """Given a header and rows, return the CSV with every text cell neutralised.

    The CSV is UTF-8 with "\\n" line ends."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([neutralise(cell) for cell in row] for row in rows)
    return buffer.getvalue().encode()
