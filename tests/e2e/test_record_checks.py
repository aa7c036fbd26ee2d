"""The Record page's own checks in a real browser: the palette marks the
object of the query on screen, the sequence is judged as the server judges it while it is
built, and Enter in a text field never submits."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from playwright.sync_api import Page, Request, expect

from tests.e2e.conftest import Lab, add_grasps, marked_grasps, ruled_out, shown_query

pytestmark = pytest.mark.e2e


@pytest.fixture
def blocker(lab: Lab) -> Iterator[list[dict]]:
    """Queries leased by another station for a test; given back afterwards."""
    held: list[dict] = []
    yield held
    for query in held:
        lab.api.delete(f"/queries/claims/{query['object']}/{query['start']}/{query['goal']}")


def test_the_palette_marks_the_object_the_queue_moved_to(
    page: Page, lab: Lab, blocker: list[dict]
) -> None:
    page.goto(lab.page_url("/"))  # Object: any, the queue chooses
    first, start, goal = shown_query(page)
    expect(page.locator("#palette .grasp.infeasible")).to_have_count(len(ruled_out(lab, first)))
    assert marked_grasps(page) == ruled_out(lab, first)
    # Make the queue move to another object after this submission: another station holds the
    # first object's queries ranked above the best query of any other object, and the one
    # demonstration decides this parent set (prior strength 0: its counts alone define it).
    for _ in range(500):
        query = lab.api.post("/queries/claim", json={"station": "blocker"}).json()["query"]
        if query["object"] != first:
            lab.api.delete(f"/queries/claims/{query['object']}/{query['start']}/{query['goal']}")
            break
        blocker.append(query)
    else:
        pytest.fail(f"no query of another object than {first} within 500 of the queue")
    assert ruled_out(lab, query["object"]) != ruled_out(lab, first), "the test needs two objects"
    default = lab.api.get("/settings").json()["prior_strength"]
    strength = {"object": first, "state": start, "goal": goal}
    assert lab.api.put("/settings/prior-strength",
                       json={**strength, "prior_strength": 0}).status_code == 204
    try:
        page.fill("#subject", "E2E-palette")
        add_grasps(page, [goal])
        page.click("#submit")
        expect(page.locator("#result")).to_contain_text("Recorded demonstration #")
        moved = page.locator(f"#query[data-start]:not([data-object='{first}'])")
        moved.wait_for()
        now = str(moved.get_attribute("data-object"))
        expect(page.locator("#palette .grasp.infeasible")).to_have_count(len(ruled_out(lab, now)))
        assert marked_grasps(page) == ruled_out(lab, now)
    finally:
        lab.api.put("/settings/prior-strength", json={**strength, "prior_strength": default})


def _others(excluded: set[int], count: int) -> list[int]:
    return [g for g in range(1, 34) if g not in excluded][:count]


def test_the_sequence_is_judged_as_the_server_judges_it(page: Page, lab: Lab) -> None:
    horizon = lab.api.get("/settings").json()["horizon"]
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "phone")
    page.locator("#query[data-object='phone']").wait_for()
    _, start, goal = shown_query(page)
    note = page.locator("#sequence-note")
    error = page.locator("[data-error-for='sequence']")
    page.fill("#subject", "E2E-rules")
    # One grasp: refused beside the sequence, and the message goes once the sequence changes.
    page.click("#submit")
    expect(error).to_be_visible()
    expect(error).to_contain_text("2 different grasps")
    add_grasps(page, [goal])
    expect(error).to_be_hidden()
    expect(note).to_have_text("Ready to record.")
    # Reaching the goal before the end: the server refuses it, so the page says so.
    a, b, *more = _others({start, goal} | ruled_out(lab, "phone"), horizon + 1)
    page.click("#clear")
    add_grasps(page, [start, a, goal, b, goal])
    expect(note).not_to_have_text("Ready to record.")
    expect(note).to_contain_text("already at step 3")
    page.click("#submit")
    expect(error).to_contain_text("first arrival at the goal")
    page.click("#undo")
    page.click("#undo")
    expect(page.locator("#sequence li")).to_have_count(3)
    expect(note).to_have_text("Ready to record.")
    expect(error).to_be_hidden()
    # Longer than the horizon allows.
    add_grasps(page, more[: horizon + 2 - 3])
    expect(page.locator("#sequence li")).to_have_count(horizon + 2)
    expect(note).to_contain_text(f"at most {horizon + 1}")
    page.click("#undo")
    expect(note).not_to_contain_text("at most")


def test_enter_in_a_text_field_does_not_submit(page: Page, lab: Lab) -> None:
    posts: list[Request] = []
    page.on("request", lambda r: posts.append(r) if r.method == "POST"
            and r.url.endswith("/api/v1/demonstrations") else None)
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "phone")
    page.locator("#query[data-object='phone']").wait_for()
    _, start, goal = shown_query(page)
    page.fill("#subject", "E2E-enter")
    page.press("#subject", "Enter")
    expect(page.locator("#grasp-search")).to_be_focused()  # Enter moves on to the grasps
    page.fill("#notes", "steady")
    page.press("#notes", "Enter")
    expect(page.locator("#grasp-search")).to_be_focused()
    expect(page.locator("[data-error-for='sequence']")).to_be_hidden()
    add_grasps(page, [goal])
    page.click("#submit")
    result = page.locator("#result[data-id]")
    expect(result).to_contain_text("Recorded demonstration #")
    recorded = lab.api.get(f"/demonstrations/{result.get_attribute('data-id')}").json()
    assert recorded["sequence"] == [start, goal] and recorded["notes"] == "steady"
    assert len(posts) == 1, [p.post_data for p in posts]  # only the Record button submitted
