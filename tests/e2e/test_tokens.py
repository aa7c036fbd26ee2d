"""Tokens in a real browser: a page asks for a token once, in an operator's
words, only where one is needed; a refused token is said to be refused; the Record page leases
its query as soon as it has a token."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from playwright.sync_api import Browser, Page, expect

from tests.e2e.conftest import Lab, PageWatch, open_page, patient

pytestmark = pytest.mark.e2e

#: The embedded viewer's start-up (software WebGL) shares the page's thread: allow for it.


@pytest.fixture
def tab(browser: Browser, watch: PageWatch) -> Iterator[Page]:
    """A tab that has no token yet (a link without #token=)."""
    page = open_page(browser, watch)
    yield page
    page.close()


def _enter_token(page: Page, token: str) -> None:
    dialog = page.locator("dialog.token-dialog")
    expect(dialog).to_be_visible()
    page.fill("#token-input", token)
    page.press("#token-input", "Enter")
    expect(dialog).to_have_count(0)


def test_record_asks_for_a_token_at_once_and_leases_when_it_has_one(tab: Page, lab: Lab) -> None:
    tab.goto(f"{lab.base_url}/")
    dialog = tab.locator("dialog.token-dialog")
    expect(dialog).to_be_visible()
    expect(dialog).to_contain_text("operator token to record")
    expect(dialog).not_to_contain_text("Bearer")
    tab.get_by_role("button", name="Cancel").click()
    lease = tab.locator("#query-lease")
    expect(lease).to_contain_text("not leased: this station has no token")
    expect(tab.locator("dialog.token-dialog")).to_have_count(0)  # asked once
    lease.get_by_role("button", name="Set token").click()
    _enter_token(tab, lab.token)
    expect(tab.locator("#query-lease[data-leased='true']")).to_contain_text("yours until")
    expect(tab.locator("#token-button")).to_have_text("Token ✓")


def test_a_refused_token_is_said_and_asked_for_again(tab: Page, lab: Lab) -> None:
    tab.goto(f"{lab.base_url}/#token=inh_not-a-token")
    dialog = tab.locator("dialog.token-dialog")
    expect(dialog).to_be_visible()
    expect(dialog).to_contain_text("was not accepted")
    _enter_token(tab, lab.token)
    expect(tab.locator("#query-lease[data-leased='true']")).to_contain_text("yours until")
    assert tab.evaluate("localStorage.getItem('inhand.token')") == lab.token


def test_the_progress_page_reads_without_a_token_and_never_asks(tab: Page, lab: Lab) -> None:
    tab.goto(f"{lab.base_url}/progress.html?object=ball")
    tab.locator("body[data-loaded='ball']").wait_for()
    expect(tab.locator("#subjects")).to_contain_text("set an API token")
    expect(tab.locator("dialog.token-dialog")).to_have_count(0)
    # A refused token is forgotten: the page still reads, the header says a token is needed.
    tab.goto(f"{lab.base_url}/progress.html?object=pen#token=inh_not-a-token")
    tab.locator("body[data-loaded='pen']").wait_for()
    expect(tab.locator("dialog.token-dialog")).to_have_count(0)
    expect(tab.locator("#token-button")).to_have_text("Set token")


def test_a_token_given_in_one_tab_is_used_by_a_new_tab_of_the_station(
    browser: Browser, lab: Lab
) -> None:
    station = patient(browser.new_context())  # one browser profile: its tabs share localStorage
    try:
        first = station.new_page()
        first.goto(lab.page_url("/data.html"))
        expect(first.locator("#token-button")).to_have_text("Token ✓")
        second = station.new_page()
        refused: list[str] = []
        second.on("response", lambda r: refused.append(r.url) if r.status == 401 else None)
        second.goto(f"{lab.base_url}/data.html")  # no #token= in the address
        expect(second.locator("#token-button")).to_have_text("Token ✓")
        expect(second.locator("#log > *").first).to_be_visible()
        expect(second.locator("dialog.token-dialog")).to_have_count(0)
        assert refused == []
    finally:
        station.close()
