"""Free text the lab stores: stripped, within its limit, without control characters."""

from __future__ import annotations

import pytest

from app.errors import InvalidInput
from app.services.limits import clean_text


def test_clean_text_strips_and_keeps_tabs_and_newlines() -> None:
    assert clean_text("  S1 \n", "subject", limit=2) == "S1"
    assert clean_text("a\tb\nc", "notes", limit=5) == "a\tb\nc"
    assert clean_text("   ", "notes", limit=5) == ""


@pytest.mark.parametrize(("value", "required", "message"), [
    ("", True, "must not be empty"),
    ("  \n", True, "must not be empty"),
    ("abcd", False, "longer than 3 characters"),
    ("a\x00b", False, "control characters"),
    ("a\x1bb", False, "control characters"),
])
def test_clean_text_refuses_naming_the_body_field(value: str, required: bool, message: str) -> None:
    with pytest.raises(InvalidInput, match=message) as refused:
        clean_text(value, "subject", limit=3, required=required)
    assert refused.value.location == ("body", "subject")
