"""The operator's walk-through at the two laptop sizes: record a demonstration, plan, browse
every page; each page fits its width and its screenshot is saved (artifacts/e2e/walk-*.png)
to be looked at."""

from __future__ import annotations

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import (
    Lab,
    add_grasps,
    assert_no_sideways_scroll,
    screenshot,
    shown_query,
)

pytestmark = pytest.mark.e2e


def test_record_plan_and_browse_every_page(laptop: Page, lab: Lab) -> None:
    page = laptop
    size = f"{page.viewport_size['width']}x{page.viewport_size['height']}"  # type: ignore[index]
    page.goto(lab.page_url("/"))
    _, start, goal = shown_query(page)
    page.fill("#subject", f"walk-{size}")
    add_grasps(page, [goal])
    page.click("#submit")
    expect(page.locator("#result")).to_contain_text(f"{start} → {goal}")
    page.locator("#hand[data-ready='true']").wait_for()
    assert_no_sideways_scroll(page)
    screenshot(page, f"walk-record-{size}")
    for path, ready in [("/plan.html?start=24&goal=20&object=pen&k=5", "#plan-table"),
                        ("/progress.html", "body[data-loaded]"),
                        ("/data.html", "#log-table"),
                        ("/expert.html?object=ball", "body[data-loaded='ball']")]:
        page.goto(f"{lab.base_url}{path}")
        page.locator(ready).first.wait_for()
        assert_no_sideways_scroll(page)
        screenshot(page, f"walk-{path[1:].split('.')[0]}-{size}")
