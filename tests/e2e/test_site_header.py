"""The header every page shares (app/templates/layout.html): brand, the five pages with the current
one marked, the token button last, reachable from the keyboard, the same at laptop sizes, and
there before any script runs (the server draws it)."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, Page, Route, expect

from tests.e2e.conftest import Lab, patient, screenshot, tab_to

pytestmark = pytest.mark.e2e

PAGES = [("/", "Record"), ("/plan.html", "Plan"), ("/progress.html", "Progress"),
         ("/data.html", "Data"), ("/expert.html", "Expert")]


@pytest.mark.parametrize(("path", "name"), PAGES, ids=[name for _, name in PAGES])
def test_every_page_has_the_header_with_itself_marked(laptop: Page, lab: Lab, path: str,
                                                      name: str) -> None:
    laptop.goto(lab.page_url(path))
    header = laptop.locator("header.site")
    expect(header.locator("a.brand")).to_have_attribute("href", "/")
    links = header.locator("nav.site[aria-label='Pages'] a")
    expect(links).to_have_text([label for _, label in PAGES])
    current = header.locator("nav.site a[aria-current='page']")
    expect(current).to_have_count(1)
    expect(current).to_have_text(name)
    expect(current).to_have_attribute("href", path)
    # The token button closes the header, after a page's own parts (Record's session).
    expect(header.locator(":scope > :last-child")).to_have_id("token-button")
    expect(header.locator("script")).to_have_count(0)
    size = laptop.viewport_size
    assert size is not None
    screenshot(laptop, f"header-{name.lower()}-{size['width']}x{size['height']}")
    tab_to(laptop, f"nav.site a[href='{path}']")


def test_index_html_marks_record(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/index.html"))
    expect(page.locator("nav.site a[aria-current='page']")).to_have_text("Record")


def test_the_header_needs_no_script(browser: Browser, lab: Lab) -> None:
    # Without any script the page has its whole header: it is not drawn after them, late.
    page = patient(browser.new_page())
    try:
        def refuse(route: Route) -> None:
            route.abort()
        page.route("**/js/*.js", refuse)
        page.goto(lab.page_url("/plan.html"))
        expect(page.locator("nav.site a")).to_have_count(len(PAGES))
        expect(page.locator("nav.site a[aria-current='page']")).to_have_text("Plan")
        expect(page.locator("#token-button")).to_have_text("Set token")
    finally:
        page.close()
