"""The Record page in a real browser: a demonstration recorded with the keyboard alone, the
queue advancing, the hand rendering the query."""

from __future__ import annotations

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import (
    Lab,
    assert_no_sideways_scroll,
    choose_object,
    rendered_view,
    screenshot,
    shows_framed_hand,
    shows_the_scene,
    tab_to,
    view_session,
)

pytestmark = pytest.mark.e2e


def _count(lab: Lab, object_id: str, state: int, goal: int, action: int) -> int:
    rows = lab.api.get("/policy/export", params={"format": "json"}).json()["policy"]
    return next((r["count"] for r in rows if (r["object"], r["state"], r["goal"], r["action"])
                 == (object_id, state, goal, action)), 0)


def test_a_demonstration_recorded_with_the_keyboard_alone(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    page.locator("#query[data-start]").wait_for()
    view_session(page)
    rendered_view(page, "record-query-view", until=shows_the_scene)  # any object: it may hide
    # the hand
    page.evaluate("document.activeElement?.blur()")  # from the top of the page, by Tab alone
    tab_to(page, "#object-choice")
    page.keyboard.type("Ball")  # type-ahead picks the option, the queue follows
    query = page.locator("#query[data-object='ball']")
    query.wait_for()
    start, goal = int(query.get_attribute("data-start")), int(query.get_attribute("data-goal"))
    object_id = str(query.get_attribute("data-object"))
    before = int(page.locator("#query-demonstrations").inner_text())
    total = lab.api.get("/demonstrations").json()["total"]
    plan = lab.api.get("/plan", params={"start": start, "goal": goal, "object": object_id,
                                        "k": 1}).json()["sequences"][0]["grasps"]
    counted = _count(lab, object_id, start, goal, plan[1])
    tab_to(page, "#subject")
    page.keyboard.type("E2E-1")
    tab_to(page, "#grasp-search")
    for grasp in plan[1:]:
        page.keyboard.type(str(grasp))
        page.keyboard.press("Enter")
    expect(page.locator("#sequence li")).to_have_count(len(plan))
    expect(page.locator("#sequence-note")).to_have_text("Ready to record.")
    rendered_view(page, "record-keyboard-view")  # the grasp typed last, on the hand
    screenshot(page, "record-page")  # docs/record-page.png is a copy of this one
    page.keyboard.press("Control+Enter")  # records from the search field

    result = page.locator("#result[data-id]")
    expect(result).to_contain_text("Recorded demonstration #")
    recorded = lab.api.get(f"/demonstrations/{result.get_attribute('data-id')}").json()
    assert recorded["sequence"] == plan and recorded["subject"] == "E2E-1"
    assert recorded["object"] == object_id
    assert lab.api.get("/demonstrations").json()["total"] == total + 1
    assert _count(lab, object_id, start, goal, plan[1]) == counted + 1
    # The queue advanced: a new query, or the same one with one more demonstration.
    query = page.locator("#query[data-start]")
    same = (int(query.get_attribute("data-start")), int(query.get_attribute("data-goal")),
            query.get_attribute("data-object")) == (start, goal, object_id)
    if same:
        expect(page.locator("#query-demonstrations")).to_have_text(str(before + 1))
    expect(page.locator("#sequence li")).to_have_count(1)  # the next query's start
    assert page.evaluate("document.activeElement.id") == "grasp-search"


def test_skip_hands_out_the_next_query(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    start, goal = choose_object(page, "pen")
    first = (str(start), str(goal))
    page.click("#skip-query")
    page.click("#skip-dialog button.primary")  # no reason (the default): nothing stored
    page.wait_for_function(
        "([s, g]) => { const q = document.querySelector('#query');"
        " return q.dataset.start !== s || q.dataset.goal !== g; }", arg=list(first))
    ranked = lab.api.get("/queries", params={"object": "pen", "limit": 5}).json()
    now = (int(page.locator("#query").get_attribute("data-start")),
           int(page.locator("#query").get_attribute("data-goal")))
    assert now in [(q["start"], q["goal"]) for q in ranked]


def test_the_page_shows_the_hand_and_errors_beside_their_field(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    page.locator("#query[data-start]").wait_for()
    page.select_option("#object-choice", "ball")  # a small object: the hand stays in view
    page.locator("#query[data-object='ball']").wait_for()
    view_session(page)
    # The hand framed in the Record page's wide strip (about 3:1, the Plan page's 4:3.4):
    # rendered_view waits for it, and fails if it never comes.
    rendered_view(page, "record-view", until=shows_framed_hand)
    page.fill("#subject", "")
    page.click("#submit")
    expect(page.locator("#record-form [data-error-for='subject']")).to_be_visible()
    expect(page.locator("#subject")).to_have_attribute("aria-invalid", "true")
    # Longer than the service allows: past the input's own limit, the API's message shows.
    goal = page.locator("#query").get_attribute("data-goal")
    page.fill("#grasp-search", str(goal))
    page.press("#grasp-search", "Enter")  # a sequence the page accepts: the server judges
    page.evaluate("document.querySelector('#subject').removeAttribute('maxlength')")
    page.fill("#subject", "x" * 129)
    page.click("#submit")
    expect(page.locator("#record-form [data-error-for='subject']")).to_contain_text("128")
    page.fill("#subject", "S-docs")  # the error is stale once the field changes
    expect(page.locator("#record-form [data-error-for='subject']")).to_be_hidden()
    assert_no_sideways_scroll(page)
