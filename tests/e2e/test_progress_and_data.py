"""The Progress and Data pages in a real browser: Fig. 8 histograms and the Fig. 6 graph drawn,
the log filtered, a retraction confirmed with the keyboard, downloads, the token prompt."""

from __future__ import annotations

import csv
import io
import json

import pytest
from playwright.sync_api import Browser, Locator, Page, expect

from tests.e2e.conftest import (
    Lab,
    PageWatch,
    assert_no_sideways_scroll,
    open_page,
    screenshot,
    tab_to,
)

pytestmark = pytest.mark.e2e


def _record(lab: Lab, object_id: str, sequence: list[int], subject: str) -> int:
    response = lab.api.post("/demonstrations", json={"object": object_id, "sequence": sequence,
                                                     "subject": subject})
    assert response.status_code == 201, response.text
    return int(response.json()["id"])


def _apply(page: Page, subject: str | None = None) -> None:
    """Apply the Data page's filters, with this subject's start typed first if given."""
    if subject is not None:
        page.fill("#subject", subject)
    page.click("#filters button[type='submit']")


def test_progress_draws_the_histograms_and_the_graph(page: Page, lab: Lab) -> None:
    for subject in ("P1", "P2", "P3"):
        _record(lab, "bottle", [2, 3, 4], subject)
    page.goto(lab.page_url("/progress.html?object=bottle"))
    page.locator("body[data-loaded='bottle']").wait_for()
    before = page.locator("#entropy-chart rect[data-series='before learning']")
    after = page.locator("#entropy-chart rect[data-series='after learning']")
    assert before.count() > 0 and after.count() > 0
    assert page.locator("#difference-chart rect").count() > 0
    report = lab.api.get("/progress/entropy", params={"object": "bottle", "bins": 20}).json()
    drawn = sum(int(r.get_attribute("data-bin") is not None) for r in before.all())
    assert drawn == sum(1 for c in report["initial"]["counts"] if c)
    expect(page.locator("#subjects rect[data-subject='P1']")).to_have_count(1)
    expect(page.locator("#graph .graph-node")).to_have_count(33)
    group_a = page.locator("#graph .graph-node[data-group='A']")  # the hubs, if there are any
    assert group_a.count() == len(lab.api.get("/graph").json()["groups"]["A"])
    group_a.first.focus()  # keyboard: a focused node lights its edges
    assert page.locator("#graph .graph-edge.lit").count() > 0
    page.check("#graph-object")
    expect(page.locator("#graph .graph-node[data-group='']")).not_to_have_count(0)
    assert_no_sideways_scroll(page)
    page.set_viewport_size({"width": 1280, "height": 2000})
    screenshot(page, "progress-page")


def test_data_filters_retract_and_download(page: Page, lab: Lab) -> None:
    kept = _record(lab, "key", [16, 17], "D-1")
    gone = _record(lab, "key", [16, 17], "D-2")
    page.goto(lab.page_url("/data.html"))
    page.locator("#log-table").wait_for()
    _apply(page, "D-2")
    rows = page.locator("#log-table tbody tr")
    expect(rows).to_have_count(1)
    expect(rows.first).to_have_attribute("data-id", str(gone))
    # Retract with the keyboard: the dialog opens on "Keep it"; Tab reaches "Retract".
    page.locator(f"#log-table tr[data-id='{gone}'] button").focus()
    page.keyboard.press("Enter")
    expect(page.locator("#retract-dialog")).to_be_visible()
    expect(page.locator("#retract-what")).to_contain_text(f"#{gone}")
    page.keyboard.press("Tab")
    page.keyboard.press("Enter")
    expect(page.locator("#data-message")).to_contain_text(f"#{gone} retracted")
    assert lab.api.get(f"/demonstrations/{gone}").json()["retracted_at"] is not None
    assert lab.api.get(f"/demonstrations/{kept}").json()["retracted_at"] is None
    expect(page.locator(f"#log-table tr[data-id='{gone}']")).to_have_class("retracted")
    # Cancelling keeps the record.
    _apply(page, "D-1")
    page.locator(f"#log-table tr[data-id='{kept}'] button").click()
    page.keyboard.press("Escape")
    assert lab.api.get(f"/demonstrations/{kept}").json()["retracted_at"] is None
    with page.expect_download() as download:
        page.click("#download-log")
    rows_csv = list(csv.DictReader(io.StringIO(download.value.path().read_text())))
    assert [int(r["id"]) for r in rows_csv] == [kept]
    expect(page.locator("#download-status")).to_contain_text("Saved inhand-demonstrations-")
    with page.expect_download() as download:
        page.click("#download-log-json")
    assert download.value.suggested_filename.endswith(".json")
    records = json.loads(download.value.path().read_text())
    assert [(r["id"], r["sequence"], r["subject"]) for r in records] == [(kept, [16, 17], "D-1")]
    with page.expect_download() as download:
        page.click("[data-export='npz']")
    assert download.value.suggested_filename.endswith(".npz")
    assert download.value.path().read_bytes()[:2] == b"PK"
    assert_no_sideways_scroll(page)
    screenshot(page, "data-page")


def test_a_page_without_a_token_asks_for_one_once(
    browser: Browser, watch: PageWatch, lab: Lab
) -> None:
    page = open_page(browser, watch)
    try:
        page.goto(f"{lab.base_url}/data.html")  # no #token= in the link
        dialog = page.locator("dialog.token-dialog")
        expect(dialog).to_be_visible()
        expect(dialog).to_contain_text("needs an API token")
        page.keyboard.type(lab.token)
        page.keyboard.press("Enter")
        page.locator("#log-table").wait_for()
        assert page.evaluate("localStorage.getItem('inhand.token')") == lab.token
        page.reload()
        page.locator("#log-table").wait_for()
        expect(page.locator("dialog.token-dialog")).to_have_count(0)
    finally:
        page.close()


LAPTOP_PAGES = {  # path: what shows once the page has loaded
    "/": "#query[data-start]",
    "/plan.html?start=11&goal=26&object=ball&k=3": "#plan-table",
    "/progress.html?object=ball": "body[data-loaded='ball']",
    "/data.html": "#log > *",
    "/expert.html?object=ball": "body[data-loaded='ball']",
}


@pytest.mark.parametrize(("width", "height"), [(1366, 768), (1024, 700)])
@pytest.mark.parametrize("path", list(LAPTOP_PAGES))
def test_laptop_screens_need_no_horizontal_scrolling(
    browser: Browser, watch: PageWatch, lab: Lab, path: str, width: int, height: int
) -> None:
    page = open_page(browser, watch, width=width, height=height)
    try:
        page.goto(lab.page_url(path))
        page.locator(LAPTOP_PAGES[path]).wait_for()
        assert_no_sideways_scroll(page)
        name = path.split("?")[0].strip("/").removesuffix(".html") or "record"
        screenshot(page, f"laptop-{name}-{width}x{height}")
        tab_to(page, "nav.site a[href='/data.html']")  # the header works from the keyboard
    finally:
        page.close()


def test_the_browser_reaches_nothing_outside_the_machine(
    browser: Browser, watch: PageWatch, lab: Lab
) -> None:
    page = open_page(browser, watch)
    try:
        page.goto(lab.page_url("/plan.html"))
        answer = page.evaluate(
            "fetch('http://example.com/').then(() => 'reached', () => 'refused')")
        assert answer == "refused"
        assert watch.outside == ["http://example.com/"]
        watch.outside.clear()  # expected here; any other test fails on such a request
    finally:
        page.close()


# Eight demonstrations of the ladle as an operator following the queue recorded them:
# under the plan comparison before the tie tolerance, Fig. 9 listed float ties such as
# 16 -> 7: 16, 9, 7 (0.08465608465608464) vs 16, 24, 7 (...65) on parent sets none of them touched.
LADLE_WALK = [[25, 20], [25, 29, 9], [25, 32, 24], [25, 16, 33], [25, 14, 31], [16, 9, 8],
              [16, 20, 14], [29, 25, 8]]


def _steps(cell: Locator) -> list[int]:
    seq = cell.locator(".seq")
    return [int(g) for g in seq.inner_text().replace("\n", "").split("→")] if seq.count() else []


def test_changed_plans_are_only_those_learning_touched(page: Page, lab: Lab) -> None:
    for index, sequence in enumerate(LADLE_WALK):
        _record(lab, "ladle", sequence, f"walk-{index % 3}")
    rows = lab.api.get("/policy/export", params={"format": "json"}).json()["policy"]
    demonstrated = {(r["state"], r["goal"]) for r in rows
                    if r["object"] == "ladle" and r["count"] > 0}
    page.goto(lab.page_url("/progress.html?object=ladle"))
    page.locator("body[data-loaded='ladle']").wait_for()
    changed = page.locator("#changed tbody tr")
    assert changed.count() > 0
    for row in changed.all():
        start, goal = (int(g) for g in row.locator("td").nth(0).inner_text().split("→"))
        before, after = _steps(row.locator("td").nth(1)), _steps(row.locator("td").nth(2))
        assert all((plan[0], plan[-1]) == (start, goal) for plan in (before, after) if plan)
        # A generated plan changes only where it passes a parent set (grasp, goal) with counts.
        assert any((grasp, goal) in demonstrated for plan in (before, after)
                   for grasp in plan[:-1]), f"{start} -> {goal}: {before} vs {after}"


def test_data_filters_by_subject_prefix_and_checks_the_dates(page: Page, lab: Lab) -> None:
    for subject in ("Prefix-A1", "prefix-a2", "PREFIX-B", "other-prefix-a"):
        _record(lab, "mug_body", [3, 1], subject)
    page.goto(lab.page_url("/data.html"))
    page.locator("#log-table").wait_for()
    _apply(page, "prefix-A")
    subjects = page.locator("#log-table tbody tr td:nth-child(5)")
    expect(subjects).to_have_count(2)
    assert sorted(subjects.all_inner_texts()) == ["Prefix-A1", "prefix-a2"]
    # Hovering a sequence names its grasps.
    names = {g["id"]: g["name"] for g in lab.api.get("/grasps").json()}
    first = page.locator("#log-table tbody tr").first.locator(".seq")
    assert first.get_attribute("title") == f"3 {names[3]} → 1 {names[1]}"
    assert first.locator(".step").first.get_attribute("title") == f"3 {names[3]}"
    # From after To says so beside To, and shows nothing until fixed.
    page.fill("#from", "2030-01-02")
    page.fill("#to", "2030-01-01")
    error = page.locator("[data-error-for='created_before']")
    expect(error).to_be_visible()
    expect(error).to_contain_text("before From")
    expect(page.locator("#to")).to_have_attribute("aria-invalid", "true")
    _apply(page)
    expect(page.locator("#log")).to_contain_text("fix the dates")
    page.fill("#to", "2030-01-03")
    expect(error).to_be_hidden()
    _apply(page)
    expect(page.locator("#log")).to_contain_text("No demonstration matches")
