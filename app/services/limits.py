"""What the lab accepts, stated once.

The API's schemas refuse longer input (422 naming the field), the services, which the CLI calls too,
apply the same numbers with `clean_text`, and the database columns hold them (String(128) for names,
Text for notes).
"""

from __future__ import annotations

import re

from app.errors import InvalidInput

#: Object ids in a request. Stored ids have at most 32 characters; a longer id within this limit
#: is answered "unknown object" with the allowed ids.
MAX_OBJECT_ID_LENGTH = 64
#: Names: a demonstration's subject and operator, a station, a token.
MAX_NAME_LENGTH = 128
#: Free text: notes of a demonstration or an execution, the reason of an expert override.
MAX_TEXT_LENGTH = 4000
#: Grasps in one sequence (a demonstration, a playback): D + 1 = 6 after holds collapse, with
#: room for holds.
MAX_SEQUENCE_LENGTH = 64
#: Rows on one page of a listing.
MAX_PAGE_SIZE = 1000
#: Free text: no control characters but tab and newline (the schema states these patterns).
TEXT_PATTERN = r"^[^\x00-\x08\x0b-\x1f]*$"
#: Required free text: also something besides whitespace.
REQUIRED_TEXT_PATTERN = r"^[^\x00-\x08\x0b-\x1f]*[^\s\x00-\x1f][^\x00-\x08\x0b-\x1f]*$"


def clean_text(value: str, field: str, *, limit: int, required: bool = False) -> str:
    """A free-text field stripped, within `limit`, without control characters.

    InvalidInput names the body field otherwise.
    """
    if not re.match(TEXT_PATTERN, value):
        raise InvalidInput(f"{field} must not contain control characters (tab and newline "
                           "are allowed)", ("body", field))
    cleaned = value.strip()
    if required and not cleaned:
        raise InvalidInput(f"{field} must not be empty", ("body", field))
    if len(cleaned) > limit:
        raise InvalidInput(f"{field} is longer than {limit} characters", ("body", field))
    return cleaned
