"""The demonstration log as CSV: every record matching the Data page's filters, oldest first.

The columns include `object`, `sequence` (as 22-24-29) and `subject`, so the file can be read
back by `inhand demo import`.
"""

from __future__ import annotations

import csv
import io

from sqlalchemy.orm import Session

from app.services.limits import MAX_PAGE_SIZE
from app.services.recording import demonstrations

CSV_HEADER = ("id", "created_at", "object", "sequence", "start", "goal", "subject", "operator",
              "notes", "retracted_at")
_PAGE = MAX_PAGE_SIZE


def export_csv(session: Session, filters: demonstrations.DemonstrationFilter) -> bytes:
    """Given the log's filters, return the matching demonstrations as CSV.

    UTF-8, header CSV_HEADER, times in ISO 8601.
    """
    rows: list[demonstrations.DemonstrationPublic] = []
    while True:
        page = demonstrations.list_page(session, filters, offset=len(rows), limit=_PAGE)
        rows.extend(page.items)
        if not page.items or len(rows) >= page.total:
            break
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    for row in reversed(rows):
        writer.writerow((
            row.id, row.created_at.isoformat(), row.object,
            demonstrations.format_sequence(row.sequence), row.start, row.goal, row.subject,
            row.operator, row.notes, row.retracted_at.isoformat() if row.retracted_at else ""))
    return buffer.getvalue().encode()
