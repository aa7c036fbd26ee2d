"""The 3D view in a real browser: nothing of viser's own over the hand, camera views, playback
that holds each grasp at the speed chosen, captions in words, and the page's content shown
before the view (time to the first hand measured and reported, not asserted)."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from playwright.sync_api import Browser, Page, expect

from tests.e2e.conftest import (
    ARTIFACTS,
    Lab,
    PageWatch,
    open_page,
    pixels,
    rendered_view,
    screenshot,
    skin_share,
    view_session,
)

pytestmark = pytest.mark.e2e

SIZES = [(1366, 768), (1024, 700)]


def _status(lab: Lab, session: str) -> dict:
    return lab.api.get(f"/viewer/sessions/{session}").json()


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).max(axis=2) > 40).mean())


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_a_book_leaves_the_fingers_visible_and_viser_adds_nothing(
    browser: Browser, watch: PageWatch, lab: Lab, width: int, height: int
) -> None:
    page = open_page(browser, watch, width=width, height=height)
    try:
        page.goto(lab.page_url("/plan.html?start=3&goal=16&object=book&k=2"))
        view_session(page)
        image = rendered_view(page, f"view3d-book-{width}x{height}", timeout=5)
        frame = page.frame_locator("#hand iframe")
        # viser's software-WebGL notice and its "Connected" panel: in the page, never shown.
        expect(frame.locator("[data-testid='floating-panel']")).to_be_hidden()
        notice = frame.locator("#webgl-software-rendering")  # SwiftShader here: it is there
        expect(notice).to_have_count(1)
        expect(notice).to_be_hidden()
        # The fingers show above and through the translucent book (the palm behind it is
        # tinted: few pixels keep the skin's own tone).
        assert skin_share(image) > 0.001, "the book hides the hand"
        expect(page.locator("#hand .viewer-caption")).to_have_text("Medium Wrap (3), book.")
        screenshot(page, f"view3d-plan-book-{width}x{height}")
    finally:
        page.close()


def test_camera_views_frame_the_hand_from_their_side(page: Page, lab: Lab) -> None:
    page.set_viewport_size({"width": 1366, "height": 768})
    page.goto(lab.page_url("/plan.html?start=3&goal=16&object=mug_body&k=2"))
    session = view_session(page)
    pictures = {"reset": rendered_view(page, "view3d-view-reset")}
    for view in ("palm", "side", "top", "reset"):
        with page.expect_response(lambda r: r.url.endswith("/camera")):
            page.locator(f"#hand [data-view='{view}']").click()
        time.sleep(1.5)  # the client draws the new camera
        image = rendered_view(page, f"view3d-view-{view}")
        assert skin_share(image) > 0.01, f"no hand from the {view} view"
        if view != "reset":
            assert _changed(image, pictures["reset"]) > 0.02, f"the {view} view is the default"
        pictures[view] = image
    # Reset comes back to the first framing.
    assert _changed(pictures["reset"], rendered_view(page, "view3d-view-reset-again")) < 0.02
    assert _status(lab, session)["clients"] == 1


def test_playback_holds_each_grasp_at_the_speed_chosen(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html?start=22&goal=29&object=pen&k=1"))
    session = view_session(page)
    rendered_view(page, "view3d-speed-start")
    page.get_by_label("Playback speed").select_option("0.5")
    expect(page.get_by_label("Playback speed")).to_have_value("0.5")
    assert _status(lab, session)["speed"] == 0.5
    grasps = lab.api.get("/plan", params={"start": 22, "goal": 29, "object": "pen",
                                          "k": 1}).json()["sequences"][0]["grasps"]
    assert len(grasps) >= 3
    names = {g["id"]: g["name"] for g in lab.api.get("/grasps").json()}
    page.locator("[data-play='0']").click()
    held, moving, samples = set(), 0, 0
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        status = _status(lab, session)
        if status["command"]["kind"] == "sequence":
            samples += 1
            position = status["grasp_position"]
            if position == int(position):
                held.add(int(position))
            else:
                moving += 1
            if not status["playing"] and status["frame"] == status["frames"] - 1:
                break
        time.sleep(0.1)
    # At half speed a grasp is held 1.6 s and a move takes 2 s: sampled every 0.1 s, the
    # middle grasps are seen held, and the moves between them too.
    assert set(range(1, len(grasps) - 1)) <= held and moving > 0, (held, moving, samples)
    caption = page.locator("#hand .viewer-caption")
    expect(caption).to_contain_text(" → ".join(names[g] for g in grasps) + ", pen:")
    expect(caption).to_contain_text(f"holding {names[grasps[-1]]} ({len(grasps)} of")


@pytest.mark.parametrize(("path", "content"), [
    ("/", ["#query[data-start]", "#palette .grasp"]),
    ("/plan.html?start=24&goal=20&object=pen&k=3", ["#plan-table"]),
])
def test_the_page_shows_its_content_before_the_view_and_time_to_first_hand(
    browser: Browser, watch: PageWatch, lab: Lab, path: str, content: list[str]
) -> None:
    page = open_page(browser, watch, width=1366, height=768)
    try:
        started = time.monotonic()
        page.goto(lab.page_url(path), wait_until="commit")
        seen: dict[str, float] = {}
        probes = {
            **{f"content {selector}": f"document.querySelector({selector!r}) !== null"
               for selector in content},
            "placeholder picture": "(() => { const i = document.querySelector("
                                   "'#hand .viewer-placeholder img'); return !!i && !i.hidden"
                                   " && i.complete && i.naturalWidth > 0; })()",
            "view embedded": "document.querySelector('#hand iframe') !== null",
            "view connected": "document.querySelector('#hand')?.dataset.connected === 'true'",
            "view ready": "document.querySelector('#hand')?.dataset.ready === 'true'",
        }
        while time.monotonic() - started < 120 and "first 3D hand" not in seen:
            for name, probe in probes.items():
                if name not in seen and page.evaluate(probe):
                    seen[name] = time.monotonic() - started
            if "view ready" in seen:
                shot = pixels(screenshot(page.locator("#hand .viewer-frame"), "view3d-first-hand"))
                if skin_share(shot) > 0.01:
                    seen["first 3D hand"] = time.monotonic() - started
            time.sleep(0.05)
        report = {name: round(at, 2) for name, at in sorted(seen.items(), key=lambda x: x[1])}
        print(f"\ntime to first hand on {path}: {report}")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        slug = "record" if path == "/" else "plan"
        (ARTIFACTS / f"time-to-first-hand-{slug}.json").write_text(json.dumps(report, indent=1))
        assert "first 3D hand" in seen, report
        # Order, not time: the page's own content comes first, the view is embedded after it,
        # and a picture of the hand stands in until the 3D hand is drawn.
        for selector in content:
            assert seen[f"content {selector}"] <= seen["view embedded"], report
        assert seen["placeholder picture"] < seen["view ready"], report
    finally:
        page.close()
