"""What an operator's walk-through found hidden or silently wrong on the pages, in a real
browser: a lease kept after a recording of another pair, the planner's reason not shown, an
undo offered where there is nothing to undo, messages under the action bar, views cut."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, Locator, Page, expect

from tests.e2e.conftest import (
    Lab,
    PageWatch,
    add_grasps,
    choose_object,
    open_page,
    ruled_out,
    screenshot,
    shown_query,
)

pytestmark = pytest.mark.e2e


def _seen_whole(page: Page, target: Locator) -> bool:
    """Whether the element is on screen and nothing (a sticky bar) covers its corners."""
    target.wait_for()
    return bool(target.evaluate("""(element) => {
      const box = element.getBoundingClientRect();
      if (box.top < 0 || box.bottom > innerHeight || box.height === 0) return false;
      const inset = 2;
      return [[box.left + inset, box.top + inset], [box.right - inset, box.bottom - inset],
              [box.left + inset, box.bottom - inset]].every(([x, y]) => {
        const hit = document.elementFromPoint(x, y);
        return hit !== null && (element.contains(hit) || hit.contains(element));
      });
    }"""))


def test_messages_stay_visible_above_the_record_bar(laptop: Page, lab: Lab) -> None:
    page = laptop
    size = page.viewport_size or {}
    page.goto(lab.page_url("/"))
    _, start, goal = shown_query(page)
    page.fill("#subject", "E2E-bar")
    too_many = [g for g in range(1, 34) if g not in {start, goal}][:5] + [goal]
    add_grasps(page, too_many)
    page.click("#submit")
    error = page.locator("[data-error-for='sequence']")
    expect(error).to_contain_text("too many")
    assert _seen_whole(page, error), "the sequence's error is covered or off screen"
    screenshot(page, f"record-too-many-{size.get('width')}")
    for _ in too_many:
        page.click("#undo")
    add_grasps(page, [goal])
    page.click("#submit")  # the query's own pair: stored without a question
    result = page.locator("#result .ok")
    expect(result).to_contain_text("Recorded demonstration #")
    assert _seen_whole(page, result), "the recording's message is covered or off screen"
    assert _seen_whole(page, page.locator("#show-goal")), "the goal is cut"


def _release(lab: Lab, object_id: str, start: int, goal: int) -> int:
    """Give back a lease through the API: 204 if it was held, 404 if not."""
    return lab.api.delete(f"/queries/claims/{object_id}/{start}/{goal}").status_code


def test_a_recording_of_another_pair_gives_the_leased_query_back(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    start, goal = choose_object(page, "phone")
    other = next(g for g in range(1, 34)
                 if g not in {start, goal} | ruled_out(lab, "phone"))
    page.fill("#subject", "E2E-lease")
    add_grasps(page, [other])
    with page.expect_response(lambda r: r.url.endswith("/queries/claim")) as claimed:
        page.click("#submit")
        confirm = page.locator("#mismatch-dialog button[value='record']")
        if confirm.is_visible():  # the page asks before storing another pair than the query
            confirm.click()
    expect(page.locator("#result")).to_contain_text("Recorded demonstration #")
    query = claimed.value.json()["query"]
    if (query["object"], query["start"], query["goal"]) != ("phone", start, goal):
        # The page holds its next query; the one it recorded beside must be free again.
        assert _release(lab, "phone", start, goal) == 404, (
            f"phone {start} -> {goal} is still leased after recording {start} -> {other}")


def test_an_empty_plan_shows_the_planners_reason(page: Page, lab: Lab) -> None:
    answer = lab.api.get("/plan", params={"start": 1, "goal": 2, "object": "bottle"}).json()
    assert answer["sequences"] == [] and answer["reason"], answer
    for order in ("policy", "success", "likelihood"):
        page.goto(lab.page_url(f"/plan.html?start=1&goal=2&object=bottle&order={order}"))
        shown = page.locator("#plans .no-plan")
        expect(shown).to_contain_text("No sequence reaches 2 from 1 with the bottle")
        expect(shown).to_contain_text(answer["reason"])


def test_undo_override_is_offered_only_on_a_cell_with_an_override(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/expert.html?object=ball"))
    page.locator("body[data-loaded='ball']").wait_for()
    page.click("button.cell[data-from='13'][data-to='14']")
    expect(page.locator("#cell-rule")).to_contain_text("single_movement")
    expect(page.locator("#override-form")).to_be_visible()
    expect(page.locator("#undo-override")).to_be_hidden()


def test_the_plan_table_fits_its_column_at_1024x700(browser: Browser, watch: PageWatch,
                                                    lab: Lab) -> None:
    page = open_page(browser, watch, width=1024, height=700)
    try:
        page.goto(lab.page_url("/plan.html?start=24&goal=20&object=pen&k=5"))
        rows = page.locator("#plan-table tbody tr")
        expect(rows).to_have_count(5)
        section = page.locator("#plans").bounding_box()
        view = page.locator("#hand").bounding_box()
        assert section and view
        table = page.locator("#plan-table").bounding_box()
        assert table and table["x"] + table["width"] <= section["x"] + section["width"] + 1
        assert table["x"] + table["width"] <= view["x"], "the table runs under the 3D view"
        for index in range(5):
            play = page.locator(f"#plan-table button[data-play='{index}']")
            play.scroll_into_view_if_needed()
            assert _seen_whole(page, play), f"the Play button of row {index + 1} is covered"
        screenshot(page, "plan-1024x700")
    finally:
        page.close()


def test_the_page_asks_before_storing_another_pair_or_a_ruled_out_grasp(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    start, goal = choose_object(page, "phone")
    excluded = ruled_out(lab, "phone") - {start, goal}
    novel = min(excluded)
    page.fill("#subject", "E2E-ask")
    add_grasps(page, [novel])
    chip = page.locator(f"#sequence li[data-grasp='{novel}']")
    expect(chip).to_have_class("chip ruled-out")  # marked before recording
    expect(chip).to_contain_text("ruled out")
    page.click("#clear")
    expect(page.locator("#sequence li")).to_have_count(1)
    expect(page.locator(f"#sequence li.start[data-grasp='{start}']")).to_be_visible()
    other = next(g for g in range(1, 34) if g not in {start, goal} | ruled_out(lab, "phone"))
    add_grasps(page, [other])
    page.click("#submit")
    dialog = page.locator("#mismatch-dialog")
    expect(dialog).to_be_visible()
    expect(dialog).to_contain_text(f"goes {start} → {other}; the query is {start} → {goal}")
    dialog.locator("button[value='cancel']").click()
    expect(dialog).to_be_hidden()
    expect(page.locator("#result")).to_be_empty()  # nothing stored
    expect(page.locator("#sequence li")).to_have_count(2)
    # The query's own pair is stored without a question.
    page.click("#undo")
    add_grasps(page, [goal])
    page.click("#submit")
    expect(page.locator("#result")).to_contain_text(f"{start} → {goal}, subject E2E-ask")
    expect(dialog).to_be_hidden()


def test_the_clicked_cells_explanation_comes_into_view_at_1024x700(
    browser: Browser, watch: PageWatch, lab: Lab
) -> None:
    page = open_page(browser, watch, width=1024, height=700)
    try:
        page.goto(lab.page_url("/expert.html?object=ball"))
        page.locator("body[data-loaded='ball']").wait_for()
        page.click("button.cell[data-from='13'][data-to='14']")
        expect(page.locator("#cell-title")).to_contain_text("13 Precision Sphere → 14 Tripod")
        expect(page.locator("#cell-title")).to_be_in_viewport(ratio=1)
        expect(page.locator("#cell-rule")).to_be_in_viewport()
    finally:
        page.close()


def test_a_camera_view_chosen_for_one_query_is_not_carried_to_the_next(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    shown_query(page)
    page.locator("#hand[data-connected='true']").wait_for()
    with page.expect_request(lambda r: r.url.endswith("/camera")) as chosen:
        page.click("#hand [data-view='top']")
    assert chosen.value.post_data_json == {"view": "top"}
    with page.expect_request(lambda r: r.url.endswith("/camera")
                             and r.post_data_json == {"view": "reset"}):
        page.click("#skip-query")
        page.click("#skip-dialog button[value='skip']")


def test_a_retraction_on_data_counts_in_the_record_header(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    _, start, goal = shown_query(page)
    page.fill("#subject", "E2E-header")
    add_grasps(page, [goal])
    page.click("#submit")
    result = page.locator("#result[data-id]")
    expect(result).to_contain_text(f"{start} → {goal}")
    recorded = result.get_attribute("data-id")
    expect(page.locator("#session-summary")).to_contain_text("Session: 1 recorded")
    page.goto(f"{lab.base_url}/data.html")  # the same tab
    page.locator(f"#log-table tr[data-id='{recorded}'] button").click()
    page.click("#retract-dialog button[value='retract']")
    expect(page.locator("#data-message")).to_contain_text(f"#{recorded} retracted")
    page.goto(f"{lab.base_url}/")
    expect(page.locator("#session-summary")).to_contain_text("Session: 0 recorded, 1 undone")


def test_an_ambiguous_search_says_why_enter_added_nothing(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    shown_query(page)
    page.fill("#grasp-search", "pris")
    page.press("#grasp-search", "Enter")
    expect(page.locator("#grasp-search-help")).to_contain_text("“pris” matches 3 grasps")
    expect(page.locator("#sequence li")).to_have_count(1)
    page.fill("#grasp-search", "prismatic 2")
    page.press("#grasp-search", "Enter")
    expect(page.locator("#sequence li")).to_have_count(2)
    expect(page.locator("#grasp-search-help")).not_to_contain_text("matches")


def test_a_date_range_error_keeps_its_fields_width(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/data.html"))
    page.locator("#log > *").first.wait_for()
    before = page.locator("#to").bounding_box()
    page.fill("#from", "2026-05-02")
    page.fill("#to", "2026-05-01")
    page.locator("#to").dispatch_event("change")
    expect(page.locator("#to-error")).to_contain_text("before From")
    after = page.locator("#to").bounding_box()
    assert before and after and abs(after["width"] - before["width"]) < 2, (before, after)
