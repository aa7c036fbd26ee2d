"""What an operator asked for, in a real browser: undo the last submission, the
session's progress per subject against the lab's target, recent subjects and a warning when
one carries over, skipping with a reason (Data, export, Progress), and the expert's page."""

from __future__ import annotations

import csv
import io
import re

import pytest
from playwright.sync_api import Browser, Page, Route, expect

from tests.e2e.conftest import (
    Lab,
    PageWatch,
    add_grasps,
    assert_no_sideways_scroll,
    open_page,
    screenshot,
)

pytestmark = pytest.mark.e2e

SIZES = [(1366, 768), (1024, 700)]


def _record_query(page: Page, subject: str, *, until_next: bool = True) -> int:
    """Record the shown query as its direct move start -> goal for `subject`; the new id.

    With `until_next`, return once the page shows the next query to record.
    """
    query = page.locator("#query[data-start]")
    query.wait_for()  # the first waits for the 3D view (software WebGL)
    before = page.locator("#result").get_attribute("data-id")
    page.fill("#subject", subject)
    add_grasps(page, [int(query.get_attribute("data-goal"))])
    page.click("#submit")
    page.wait_for_function("(before) => (document.querySelector('#result').dataset.id ?? before)"
                           " !== before", arg=before)
    if until_next:
        # The result shows before the next query is leased and drawn: until the Record button
        # is no longer busy the query box may still show the pair just recorded.
        expect(page.locator("#submit")).not_to_have_attribute("aria-busy", "true")
    return int(page.locator("#result").get_attribute("data-id"))


def test_the_session_counts_per_subject_and_undoes_its_last_recording(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    expect(page.locator("#session-summary")).to_contain_text("Session: none yet (target 20 each)")
    expect(page.locator("#undo-recording")).to_be_disabled()
    first = _record_query(page, "U1")
    # The subject carries over to the next query: said beside the field until it is confirmed.
    carried = page.locator("#subject-carried")
    expect(carried).to_be_visible()
    expect(carried).to_contain_text("carried over")
    expect(carried).to_have_attribute("title", re.compile(f"Subject U1 carried over from #{first}"))
    page.click("#same-subject")
    expect(carried).to_be_hidden()
    second = _record_query(page, "U1")
    page.fill("#subject", "U2")
    expect(carried).to_be_hidden()  # a subject typed for this query is no carry-over
    third = _record_query(page, "U2")
    expect(page.locator("#session-summary")).to_contain_text("Session: 3 recorded")
    expect(page.locator("#session-subjects li[data-subject='U1']")).to_have_attribute(
        "data-count", "2")
    expect(page.locator("#session-subjects li[data-subject='U1']")).to_contain_text("2/20")
    expect(page.locator("#session-subjects li[data-subject='U2']")).to_contain_text("1/20")
    # Recent subjects are offered in the picker, most recent first.
    options = page.locator("#recent-subjects option")
    expect(options.first).to_have_attribute("value", "U2")
    assert "U1" in [o.get_attribute("value") for o in options.all()]
    for width, height in SIZES:
        page.set_viewport_size({"width": width, "height": height})
        assert_no_sideways_scroll(page)
        expect(page.locator("#submit")).to_be_in_viewport()
        expect(page.locator("#undo-recording")).to_be_in_viewport()
        # The current subject's count is whole, left of the undo button (not cut by it).
        count = page.locator("#session-subjects li.current .count").bounding_box()
        undo = page.locator("#undo-recording").bounding_box()
        assert count is not None and undo is not None
        assert count["x"] + count["width"] <= undo["x"]
        screenshot(page, f"record-session-{width}x{height}")

    # Undo (Alt+Z) asks first, then retracts the last recording as the Data page does.
    page.keyboard.press("Alt+z")
    dialog = page.locator("#undo-dialog")
    expect(dialog).to_be_visible()
    expect(dialog).to_contain_text(f"#{third}")
    expect(dialog).to_contain_text("subject U2")
    page.click("#undo-dialog button[value='retract']")
    expect(page.locator("#result")).to_contain_text(f"Demonstration #{third} retracted")
    assert lab.api.get(f"/demonstrations/{third}").json()["retracted_at"] is not None
    assert lab.api.get(f"/demonstrations/{second}").json()["retracted_at"] is None
    expect(page.locator("#session-summary")).to_contain_text("2 recorded, 1 undone")
    expect(page.locator("#session-subjects li[data-subject='U2']")).to_have_count(0)
    # Within the session: a reload keeps its recordings, and the next undo is the one before.
    page.reload()
    expect(page.locator("#session-summary")).to_contain_text("2 recorded, 1 undone")
    expect(page.locator("#subject")).to_have_value("U2")
    expect(carried).to_be_visible()
    page.click("#undo-recording")
    expect(page.locator("#undo-dialog")).to_contain_text(f"#{second}")
    page.click("#undo-dialog button[value='cancel']")
    assert lab.api.get(f"/demonstrations/{second}").json()["retracted_at"] is None


def test_typing_the_next_subject_while_the_next_query_loads_keeps_the_keys(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    page.locator("#query[data-start]").wait_for()
    held: list[Route] = []  # the next query's lease, answered when the test says
    page.route("**/api/v1/queries/claim", held.append)
    _record_query(page, "K1", until_next=False)
    page.fill("#subject", "K2")  # the operator goes on while the next query loads
    page.wait_for_function("() => document.querySelector('#submit').disabled")
    assert held
    for route in held:
        route.continue_()
    page.unroute("**/api/v1/queries/claim")
    expect(page.locator("#submit")).to_be_enabled()
    page.keyboard.type("b")  # the focus stayed in Subject: the keys go on landing there
    expect(page.locator("#subject")).to_have_value("K2b")
    expect(page.locator("#grasp-search")).to_have_value("")


def test_a_skip_with_a_reason_is_stored_listed_exported_and_shown_as_evidence(
    browser: Browser, watch: PageWatch, page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "phone")
    query = page.locator("#query[data-object='phone']")
    query.wait_for()
    start, goal = int(query.get_attribute("data-start")), int(query.get_attribute("data-goal"))
    page.keyboard.press("Alt+n")
    dialog = page.locator("#skip-dialog")
    expect(dialog).to_be_visible()
    page.check("#skip-dialog input[value='could_not_do_it']")
    page.click("#skip-dialog button.primary")
    expect(dialog.locator("#skip-subject-error")).to_contain_text("Enter the subject")
    # The subject is filled in the dialog itself, and the station keeps it.
    page.fill("#skip-subject", "K1")
    screenshot(page, "record-skip-dialog")
    page.click("#skip-dialog button.primary")
    expect(page.locator("#result")).to_contain_text(
        f"Skipped {start} → {goal} (Phone) for K1: the subject could not do it")
    expect(page.locator("#subject")).to_have_value("K1")
    page.wait_for_function(  # the queue moved on to another (start, goal)
        "([s, g]) => { const q = document.querySelector('#query');"
        " return q.dataset.start !== s || q.dataset.goal !== g; }", arg=[str(start), str(goal)])
    skips = lab.api.get("/queries/skips", params={"subject_prefix": "K1"}).json()["items"]
    assert [(s["object"], s["start"], s["goal"], s["reason"]) for s in skips] == [
        ("phone", start, goal, "could_not_do_it")]
    # "Other" needs a word on what happened.
    page.click("#skip-query")
    page.check("#skip-dialog input[value='other']")
    page.click("#skip-dialog button.primary")
    expect(dialog.locator(".form-error")).to_contain_text("Say what happened")
    page.fill("#skip-notes", "fire alarm")
    page.click("#skip-dialog button.primary")
    expect(page.locator("#result")).to_contain_text("other (fire alarm)")

    # A second subject could not do it either: Progress shows the query as hard.
    lab.api.post("/queries/skips", json={"object": "phone", "start": start, "goal": goal,
                                         "subject": "K2", "reason": "could_not_do_it"})
    progress = open_page(browser, watch)
    try:
        progress.goto(f"{lab.base_url}/progress.html?object=phone")  # open to read, no token
        progress.locator("body[data-loaded='phone']").wait_for()
        row = progress.locator(f"#hard-table tr[data-start='{start}'][data-goal='{goal}']")
        expect(row).to_contain_text("2")
        expect(row.locator("a", has_text="Expert")).to_have_attribute(
            "href", f"/expert.html?object=phone&from={start}&to={goal}")
    finally:
        progress.close()

    # The Data page lists the skips under its filters, and downloads them.
    page.goto(lab.page_url("/data.html"))
    page.fill("#subject", "k")
    page.click("#filters button[type='submit']")
    table = page.locator("#skips-table")
    expect(table.locator("tbody tr")).to_have_count(3)
    expect(table.locator("tbody tr", has_text="fire alarm")).to_have_count(1)
    page.select_option("#skip-reason", "could_not_do_it")
    expect(table.locator("tbody tr")).to_have_count(2)
    with page.expect_download() as download:
        page.click("#download-skips")
    rows = list(csv.DictReader(io.StringIO(download.value.path().read_text())))
    assert [(r["subject"], r["reason"]) for r in rows] == [
        ("K1", "could_not_do_it"), ("K2", "could_not_do_it")]
    page.locator("#skips-title").scroll_into_view_if_needed()
    screenshot(page, "data-skips")


def test_the_expert_overrides_a_cell_after_seeing_what_it_changes_and_undoes_it(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/expert.html?object=ball"))
    page.locator("body[data-loaded='ball']").wait_for()
    cells = page.locator("#class-matrix button.cell")
    expect(cells).to_have_count(33 * 32)
    cell = page.locator("button.cell[data-from='13'][data-to='14']")
    expect(cell).to_have_text("E")  # the class in a letter as well as a colour
    # One Tab stop: the arrow keys walk the matrix.
    cell.focus()
    page.keyboard.press("ArrowLeft")
    assert page.evaluate("document.activeElement.dataset.to") == "12"
    page.keyboard.press("ArrowRight")
    page.keyboard.press("Enter")
    expect(page.locator("#cell-title")).to_contain_text("13 Precision Sphere → 14 Tripod")
    expect(page.locator("#cell-rule")).to_contain_text("single_movement")
    expect(page.locator("#cell-rule")).to_contain_text("single in-hand movement")
    expect(page.locator("#cell-movements")).to_have_text(
        "finger gaiting (the ring and little fingers lift)")

    page.check("#override-form input[value='impossible']")
    impact = lab.api.get("/transitions/13/14/impact",
                         params={"object": "ball", "class": "impossible"}).json()
    expect(page.locator("#impact-counts")).to_contain_text(
        f"{impact['parent_sets_changed']} parent sets of the learned policy and "
        f"{impact['plans_changed']} generated plans change")
    changed = [p for p in impact["plans"] if p["before"] != p["after"]]
    expect(page.locator("#impact-plans tbody tr")).to_have_count(len(changed))
    moved = [c for c in impact["policy_changes"] if c["action_before"] != c["action_after"]]
    expect(page.locator("#impact-policy tbody tr")).to_have_count(len(moved))
    for row in page.locator("#impact-policy tbody tr").all():  # Now differs from After
        now, after = (row.locator("td").nth(k).inner_text() for k in (1, 2))
        assert now != after
    page.click("#apply-override")
    expect(page.locator("#reason-error")).to_contain_text("Say why")
    page.fill("#reason", "the ball rolls off the two fingertips")
    expect(page.locator("#reason-error")).to_be_hidden()
    for width, height in SIZES:
        page.set_viewport_size({"width": width, "height": height})
        assert_no_sideways_scroll(page)
        screenshot(page, f"expert-{width}x{height}")
    page.set_viewport_size({"width": 1366, "height": 1100})
    page.evaluate("window.scrollTo(0, 0)")
    screenshot(page, "expert-page")  # docs/expert-page.png is a copy of this one
    page.click("#apply-override")
    expect(page.locator("#override-result")).to_contain_text("Stored: 13 → 14 is impossible")
    expect(cell).to_have_class("cell impossible overridden selected")
    plan = impact["plans"][0]
    now = lab.api.get("/plan", params={"start": plan["start"], "goal": plan["goal"],
                                       "object": "ball"}).json()["sequences"]
    assert now[0]["grasps"] == plan["after"]["grasps"]  # the policy uses the override
    history = page.locator("#history-table tbody tr").first
    expect(history).to_contain_text("rule → impossible")
    expect(history).to_contain_text("the ball rolls off")

    # Undo shows its own impact first, then the rules decide again.
    page.click("#undo-override")
    expect(page.locator("#impact")).to_contain_text("Undoing the override: impossible → easy")
    page.click("#apply-override")
    expect(page.locator("#override-result")).to_contain_text("Undone")
    expect(cell).to_have_class("cell easy selected")
    expect(page.locator("#history-table tbody tr").first).to_contain_text("undone")
    now = lab.api.get("/plan", params={"start": plan["start"], "goal": plan["goal"],
                                       "object": "ball"}).json()["sequences"]
    assert now[0]["grasps"] == plan["before"]["grasps"]


def test_the_expert_reviews_a_demonstrated_impossible_move_and_gives_it_a_class(
    page: Page, lab: Lab
) -> None:
    for k in range(3):  # the bottle's body to a pinch of its cap: a slide and two movements
        response = lab.api.post("/demonstrations", json={
            "object": "bottle", "sequence": [3, 9], "subject": f"S{k}"})
        assert response.status_code == 201, response.text
    page.goto(lab.page_url("/expert.html?object=bottle"))
    page.locator("body[data-loaded='bottle']").wait_for()
    row = page.locator("#novel-table tbody tr")
    expect(row).to_have_count(1)
    expect(row).to_contain_text("3")
    expect(row).to_contain_text("S0, S1, S2")
    expect(row).to_contain_text("impossible (slide_and_regrasp)")
    [novel] = lab.api.get("/transitions/novel", params={"object": "bottle"}).json()
    expect(row).to_contain_text(f"{novel['p_inferred']:.2f} ({novel['p_low']:.2f}–")
    cell = page.locator('button.cell[data-from="3"][data-to="9"]')
    expect(cell).to_have_class("cell impossible disagrees")
    row.get_by_role("button", name="Review").click()
    expect(page.locator("#cell-title")).to_contain_text("3 Medium Wrap → 9 Palmar Pinch")
    expect(page.locator("#cell-inferred")).to_contain_text(
        "the demonstrations disagree with the class")
    screenshot(page, "expert-inferred-p")
    page.check("#override-form input[value='complex']")
    page.fill("#reason", "three subjects slide up and pinch the cap in one go")
    expect(page.locator("#impact")).to_contain_text("complex")
    page.click("#apply-override")
    expect(page.locator("#override-result")).to_contain_text("Stored: 3 → 9 is complex")
    expect(page.locator("#novel")).to_contain_text("No standing demonstration")
    screenshot(page, "expert-novel-reviewed")
