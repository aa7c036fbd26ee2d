"""The demonstration log as CSV or JSON: every record matching the Data page's filters.

Oldest first. The CSV's columns include `object`, `sequence` (as 22-24-29) and `subject`, so the
file can be read back by `inhand demo import`; the JSON holds the records as GET /demonstrations
gives them.
"""

from __future__ import annotations

import json

from sqlalchemy.orm import Session

from app.services.csv_cells import csv_bytes
from app.services.limits import MAX_PAGE_SIZE
from app.services.recording import demonstrations

CSV_HEADER = ("id", "created_at", "object", "sequence", "start", "goal", "subject", "operator",
              "notes", "retracted_at")
_PAGE = MAX_PAGE_SIZE


def matching(session: Session, filters: demonstrations.DemonstrationFilter,
             ) -> list[demonstrations.DemonstrationPublic]:
    """Given the log's filters, return every matching demonstration, oldest first."""
    rows: list[demonstrations.DemonstrationPublic] = []
    while True:
        page = demonstrations.list_page(session, filters, offset=len(rows), limit=_PAGE)
        rows.extend(page.items)
        if not page.items or len(rows) >= page.total:
            break
    return rows[::-1]


def export_csv(rows: list[demonstrations.DemonstrationPublic]) -> bytes:
    """Given demonstrations, return them as CSV (UTF-8, header CSV_HEADER, ISO 8601 times)."""
    return csv_bytes(CSV_HEADER, (
        (row.id, row.created_at.isoformat(), row.object,
         demonstrations.format_sequence(row.sequence), row.start, row.goal, row.subject,
         row.operator, row.notes, row.retracted_at.isoformat() if row.retracted_at else "")
        for row in rows))


def export_json(rows: list[demonstrations.DemonstrationPublic]) -> bytes:
    """Given demonstrations, return them as the JSON array GET /demonstrations lists.

    Each sequence is a list of grasp ids.
    """
    return json.dumps([row.model_dump(mode="json") for row in rows],
                      ensure_ascii=False).encode()
