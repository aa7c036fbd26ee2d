"""The Plan page and the 3D view in a real browser: plan, play, pause and step a sequence; the
canvas shows the hand; two pages with two objects keep separate views."""

from __future__ import annotations

import time

import pytest
from playwright.sync_api import Browser, Page, expect

from tests.e2e.conftest import (
    PATIENCE_SECONDS,
    Lab,
    PageWatch,
    assert_no_sideways_scroll,
    changed_share,
    moved_share,
    open_page,
    rendered_view,
    screenshot,
    shows_framed_hand,
    shows_the_scene,
    view_session,
)

pytestmark = pytest.mark.e2e


def _status(lab: Lab, session: str) -> dict:
    return lab.api.get(f"/viewer/sessions/{session}").json()


def _wait(lab: Lab, session: str, condition) -> dict:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + PATIENCE_SECONDS
    while True:
        status = _status(lab, session)
        if condition(status):
            return status
        assert time.monotonic() < deadline, f"viewer never reached the state: {status}"
        time.sleep(0.2)



def test_plan_play_pause_and_step_a_sequence(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html?start=11&goal=26&object=ball&policy=learned&k=3"))
    rows = page.locator("#plan-table tbody tr")
    expect(rows).to_have_count(3)
    api_plan = lab.api.get("/plan", params={"start": 11, "goal": 26, "object": "ball",
                                            "k": 3}).json()["sequences"]
    shown = [row.locator(".seq").inner_text().replace("\n", "").split("→")
             for row in rows.all()]
    assert [[int(g) for g in grasps] for grasps in shown] == [s["grasps"] for s in api_plan]
    session = view_session(page)
    # The view's start-up (software WebGL here) runs on the page's thread: wait for its picture.
    rendered_view(page, "plan-view-start")
    longest = max(range(3), key=lambda k: len(api_plan[k]["grasps"]))
    grasps = api_plan[longest]["grasps"]
    page.locator(f"[data-play='{longest}']").click()
    end = _wait(lab, session, lambda s: s["command"]["kind"] == "sequence" and s["frames"]
                and s["frame"] == s["frames"] - 1 and not s["playing"])  # played to the end
    assert end["command"]["grasps"] == grasps and end["command"]["object"] == "ball"
    assert end["grasp_position"] == len(grasps) - 1
    toggle = page.locator(".viewer-controls button").nth(1)
    # The page polls while playing; a page busy with software WebGL may answer late.
    expect(toggle).to_have_text("Play")
    with page.expect_response(lambda r: r.url.endswith("/step")):
        page.get_by_role("button", name="Previous grasp").click()
    back = _wait(lab, session, lambda s: s["grasp_position"] == len(grasps) - 2)
    assert back["paused"]
    expect(page.locator(".viewer-caption")).to_contain_text(f"({len(grasps) - 1} of {len(grasps)})")
    with page.expect_response(lambda r: r.url.endswith("/resume")):
        toggle.click()
    _wait(lab, session, lambda s: s["grasp_position"] == len(grasps) - 1 and not s["playing"])
    # Repeat, pause while playing, then step forward grasp by grasp.
    page.get_by_label("Repeat").check()
    page.locator("[data-play='0']").click()
    _wait(lab, session, lambda s: s["command"]["grasps"] == api_plan[0]["grasps"]
          and s["command"]["loop"] and s["playing"])
    expect(toggle).to_have_text("Pause")  # the page's poll, as above
    toggle.click()
    paused = _wait(lab, session, lambda s: s["paused"] and not s["playing"])
    expect(toggle).to_have_text("Play")  # the page has the answer
    # Each grasp is held 0.8 s, so the pause often lands on one; on the last, step back.
    last = len(api_plan[0]["grasps"]) - 1
    button = "Previous grasp" if paused["grasp_position"] == last else "Next grasp"
    with page.expect_response(lambda r: r.url.endswith("/step")):
        page.get_by_role("button", name=button).click()
    stepped = _wait(lab, session, lambda s: s["grasp_position"] != paused["grasp_position"])
    assert stepped["grasp_position"] == int(stepped["grasp_position"])
    assert_no_sideways_scroll(page)
    screenshot(page, "plan-page")


def test_errors_of_the_plan_form_appear_next_to_the_field(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html"))
    view_session(page)  # the embedded viewer's start-up shares the page's thread: let it finish
    rendered_view(page, "plan-errors-view", until=shows_the_scene)
    page.fill("#k", "99")
    page.click("button[type='submit']")
    error = page.locator("[data-error-for='k']")
    expect(error).to_be_visible()
    expect(error).to_contain_text("50")
    expect(page.locator("#k")).to_have_attribute("aria-invalid", "true")


def test_two_pages_with_two_objects_keep_separate_views(
    browser: Browser, watch: PageWatch, lab: Lab
) -> None:
    pen, ball = open_page(browser, watch), open_page(browser, watch)
    try:
        pen.goto(lab.page_url("/plan.html?start=22&goal=29&object=pen&k=2"))
        ball.goto(lab.page_url("/plan.html?start=11&goal=26&object=ball&k=2"))
        pen_session, ball_session = view_session(pen), view_session(ball)
        assert pen_session != ball_session
        _wait(lab, pen_session, lambda s: s["command"]["object"] == "pen")
        _wait(lab, ball_session, lambda s: s["command"]["object"] == "ball")
        ball_before = rendered_view(ball, "two-pages-ball-before")
        pen_before = rendered_view(pen, "two-pages-pen-before")
        pen.locator("[data-play='0']").click()
        _wait(lab, pen_session, lambda s: s["command"]["kind"] == "sequence")
        # The pen's hand drawn moving on its page: were the views shared, the ball page would
        # have been sent the same frames.
        pen_view = rendered_view(pen, "two-pages-pen",
                                 until=lambda image: moved_share(image, pen_before) > 0.01)
        ball_after = rendered_view(ball, "two-pages-ball-after")
        ball_status = _status(lab, ball_session)
        assert ball_status["command"] == {"kind": "grasp", "grasps": [11], "object": "ball",
                                          "loop": False}
        assert ball_status["clients"] == 1 and _status(lab, pen_session)["clients"] == 1
        assert moved_share(ball_before, ball_after) < 0.002  # the ball's hand did not move
        assert changed_share(pen_view, ball_after) > 0.01  # and the two views differ
    finally:
        pen.close()
        ball.close()


def test_the_canvas_renders_the_hand(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html?start=13&goal=26&object=ball&k=1"))
    view_session(page)
    rendered_view(page, "plan-view", until=shows_framed_hand)  # fails if it never shows


def _shown_sequences(page: Page) -> list[list[int]]:
    rows = page.locator("#plan-table tbody tr")
    return [[int(g) for g in row.locator(".seq").inner_text().replace("\n", "").split("→")]
            for row in rows.all()]


def test_plan_page_names_its_order_and_switches_between_orders(page: Page, lab: Lab) -> None:
    query = {"start": 24, "goal": 20, "object": "pen", "k": 3}
    page.goto(lab.page_url("/plan.html?start=24&goal=20&object=pen&k=3"))
    expect(page.locator("#plan-table tbody tr")).to_have_count(3)
    expect(page.locator("#order-reason")).to_contain_text("the policy itself generates")
    generated = lab.api.get("/plan", params=query).json()["sequences"]
    assert _shown_sequences(page) == [s["grasps"] for s in generated]
    page.get_by_label("most probable for a human").check()
    page.get_by_role("button", name="Plan", exact=True).click()
    expect(page.locator("#order-reason")).to_contain_text("By policy probability")
    likeliest = lab.api.get("/plan", params={**query, "order": "likelihood"}).json()["sequences"]
    assert _shown_sequences(page) == [s["grasps"] for s in likeliest]
    assert "order=likelihood" in page.url
    screenshot(page, "plan-orders")
    # On a laptop screen the answer is below the form: Plan brings its first rows into view.
    page.set_viewport_size({"width": 1024, "height": 700})
    page.evaluate("window.scrollTo(0, 0)")
    page.get_by_label("most likely to succeed").check()
    page.get_by_role("button", name="Plan", exact=True).click()
    expect(page.locator("#order-reason")).to_contain_text("By probability of success")
    expect(page.locator("#plan-table tbody tr").first).to_be_in_viewport(ratio=1)
    # The review's example: the likeliest pen sequence 24 -> 20 is the direct, unsure move.
    assert generated[0]["success_probability"] > likeliest[0]["success_probability"]


def test_the_scene_follows_the_object_and_the_plan(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html?start=22&goal=29&object=pen&k=2"))
    expect(page.locator("#plan-table tbody tr")).to_have_count(2)
    session = view_session(page)
    _wait(lab, session, lambda s: s["command"]["object"] == "pen")
    # Another object: the hand holds it at once, before any Play.
    page.select_option("#object", "ball")
    _wait(lab, session, lambda s: s["command"] == {
        "kind": "grasp", "grasps": [22], "object": "ball", "loop": False})
    # After a row was played, pressing Plan shows the planned start with its object again.
    page.select_option("#start", "11")
    page.select_option("#goal", "26")
    page.get_by_role("button", name="Plan", exact=True).click()
    expect(page.locator("#plan-table tbody tr").first).to_contain_text("11")
    page.locator("[data-play='0']").click()
    _wait(lab, session, lambda s: s["command"]["kind"] == "sequence")
    page.get_by_role("button", name="Plan", exact=True).click()
    _wait(lab, session, lambda s: s["command"] == {
        "kind": "grasp", "grasps": [11], "object": "ball", "loop": False})
