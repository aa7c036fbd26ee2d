"""Idempotency-Key: a retried POST returns the first answer and is stored once."""

from __future__ import annotations

import hashlib
import json
import re
from datetime import UTC, datetime

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.tables import IdempotencyKeyRow
from app.errors import Conflict, InvalidInput

MAX_KEY_LENGTH = 128
#: Printable Latin-1 (what an HTTP header carries) without spaces at either end, as the schema
#: states it: no control characters, no NBSP (\xa0) or soft hyphen (\xad).
_VISIBLE = r"\x21-\x7e\xa1-\xac\xae-\xff"
KEY_PATTERN = rf"^[{_VISIBLE}]([{_VISIBLE} ]*[{_VISIBLE}])?$"


def request_hash(body: object) -> str:
    """A stable digest of a request body, to detect a key reused for another request."""
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def reserve(session: Session, key: str, digest: str) -> IdempotencyKeyRow | None:
    """Return the stored answer for `key` if there is one.

    Else reserve the key in this transaction (a concurrent request with the same key waits for
    it, then replays).
    """
    if len(key) > MAX_KEY_LENGTH or not re.match(KEY_PATTERN, key):
        raise InvalidInput(f"Idempotency-Key must be 1 to {MAX_KEY_LENGTH} printable characters",
                           ("header", "idempotency-key"))
    existing = session.get(IdempotencyKeyRow, key)
    if existing is None:
        try:
            with session.begin_nested():
                session.add(IdempotencyKeyRow(key=key, request_hash=digest, status_code=0,
                                              response="", created_at=datetime.now(UTC)))
            return None
        except IntegrityError:
            existing = session.get(IdempotencyKeyRow, key, populate_existing=True)
    if existing is None or existing.request_hash != digest:
        raise Conflict("this Idempotency-Key was already used for a different request",
                       ("header", "idempotency-key"))
    return existing


def store(session: Session, key: str, status_code: int, response: object) -> None:
    """Save the answer given under a reserved key."""
    row = session.get_one(IdempotencyKeyRow, key)
    row.status_code = status_code
    row.response = json.dumps(response)
