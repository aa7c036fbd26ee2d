"""Spreadsheet-safe CSV cells: formula-looking text is quoted, numbers and other text are not."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from app.services.csv_cells import csv_bytes, neutralise, restore


@pytest.mark.parametrize("text", ['=HYPERLINK("http://x","y")', "+cmd|calc", "-2+3", "@SUM(A1)",
                                  "\t=1", "\r=1"])
def test_text_a_spreadsheet_would_run_gets_a_leading_quote_and_reads_back(text: str) -> None:
    assert neutralise(text) == "'" + text
    assert restore("'" + text) == text


@pytest.mark.parametrize("cell", ["S1", "24-14-27", "", "it's fine", "a=b", 3, -0.25,
                                  np.float64(-1.5), None])
def test_other_cells_are_written_as_they_are(cell: object) -> None:
    assert neutralise(cell) is cell


def test_restore_keeps_a_quote_the_operator_typed() -> None:
    assert restore("'quoted'") == "'quoted'"


def test_the_file_has_the_header_and_neutralised_rows() -> None:
    text = csv_bytes(("subject", "q"), [("=1+1", -0.5), ("S2", 1)]).decode()
    assert list(csv.reader(io.StringIO(text))) == [["subject", "q"], ["'=1+1", "-0.5"],
                                                  ["S2", "1"]]
