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
    PATIENCE_SECONDS,
    Lab,
    PageWatch,
    drawn_share,
    moved_share,
    open_page,
    pixels,
    rendered_view,
    screenshot,
    shows_framed_hand,
    skin_share,
    view_session,
)

pytestmark = pytest.mark.e2e

SIZES = [(1366, 768), (1024, 700)]


def _status(lab: Lab, session: str) -> dict:
    return lab.api.get(f"/viewer/sessions/{session}").json()


def _fingers_show(image: np.ndarray) -> bool:
    """Whether some of the hand keeps its skin's tone in the picture (a book before it)."""
    return skin_share(image) > 0.001



@pytest.mark.parametrize(("width", "height"), SIZES)
def test_a_book_leaves_the_fingers_visible_and_viser_adds_nothing(
    browser: Browser, watch: PageWatch, lab: Lab, width: int, height: int
) -> None:
    page = open_page(browser, watch, width=width, height=height)
    try:
        page.goto(lab.page_url("/plan.html?start=3&goal=16&object=book&k=2"))
        view_session(page)
        # The fingers show above and through the translucent book (the palm behind it is
        # tinted: few pixels keep the skin's own tone).
        image = rendered_view(page, f"view3d-book-{width}x{height}", until=_fingers_show)
        frame = page.frame_locator("#hand iframe")
        # viser's software-WebGL notice and its "Connected" panel: in the page, never shown.
        expect(frame.locator("[data-testid='floating-panel']")).to_be_hidden()
        notice = frame.locator("#webgl-software-rendering")  # SwiftShader here: it is there
        expect(notice).to_have_count(1)
        expect(notice).to_be_hidden()
        assert _fingers_show(image), "the book hides the hand"
        expect(page.locator("#hand .viewer-caption")).to_have_text("Medium Wrap (3), book.")
        screenshot(page, f"view3d-plan-book-{width}x{height}")
    finally:
        page.close()


def test_camera_views_frame_the_hand_from_their_side(page: Page, lab: Lab) -> None:
    page.set_viewport_size({"width": 1366, "height": 768})
    # A pen leaves the skin's own tone on most of the hand (a mug tints the fingers behind it).
    page.goto(lab.page_url("/plan.html?start=24&goal=20&object=pen&k=2"))
    session = view_session(page)
    before = rendered_view(page, "view3d-view-first")
    pictures = {}
    for view in ("palm", "side", "top", "reset"):
        with page.expect_response(lambda r: r.url.endswith("/camera")):
            page.locator(f"#hand [data-view='{view}']").click()

        def seen_from_its_side(image: np.ndarray, before: np.ndarray = before) -> bool:
            """The client drew the new camera: something, and not the view before it."""
            return drawn_share(image) > 0.05 and moved_share(image, before) > 0.02

        pictures[view] = before = rendered_view(page, f"view3d-view-{view}",
                                                until=seen_from_its_side, steady=True)
    for view in ("palm", "side", "top"):
        assert moved_share(pictures[view], pictures["reset"]) > 0.02, f"{view} is the default"
    # A view is the same from wherever the camera was: the palm's again, from the reset view.
    with page.expect_response(lambda r: r.url.endswith("/camera")):
        page.locator("#hand [data-view='palm']").click()

    def the_palm_view_again(image: np.ndarray) -> bool:
        return moved_share(image, pictures["palm"]) < 0.005

    rendered_view(page, "view3d-view-palm-again", until=the_palm_view_again, steady=True)
    assert _status(lab, session)["clients"] == 1


def test_playback_holds_each_grasp_at_the_speed_chosen(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/plan.html?start=24&goal=20&object=pen&k=1"))
    session = view_session(page)
    rendered_view(page, "view3d-speed-start")
    page.get_by_label("Playback speed").select_option("0.5")
    expect(page.get_by_label("Playback speed")).to_have_value("0.5")
    assert _status(lab, session)["speed"] == 0.5
    grasps = lab.api.get("/plan", params={"start": 24, "goal": 20, "object": "pen",
                                          "k": 1}).json()["sequences"][0]["grasps"]
    assert len(grasps) >= 3
    names = {g["id"]: g["name"] for g in lab.api.get("/grasps").json()}
    page.locator("[data-play='0']").click()
    held, moving, samples = set(), 0, 0
    deadline = time.monotonic() + PATIENCE_SECONDS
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


#: Recorded by the page itself (a MutationObserver from before its first script), so that a
#: page thread busy with software WebGL does not blur the times: ms since navigation.
MILESTONES = """
window.__seen = {};
const probes = {
  content: () => (location.pathname.endsWith("/plan.html")
    ? document.querySelector("#plan-table")
    : document.querySelector("#query[data-start]") && document.querySelector("#palette .grasp")),
  "placeholder picture": () => {
    const picture = document.querySelector("#hand .viewer-placeholder img");
    return picture && !picture.hidden && picture.complete && picture.naturalWidth > 0;
  },
  "view embedded": () => document.querySelector("#hand iframe"),
  "view connected": () => document.querySelector("#hand")?.dataset.connected === "true",
  "view ready": () => document.querySelector("#hand")?.dataset.ready === "true",
};
const check = () => {
  for (const [name, probe] of Object.entries(probes)) {
    if (!(name in window.__seen) && probe()) window.__seen[name] = performance.now();
  }
};
new MutationObserver(check).observe(document, { subtree: true, childList: true, attributes: true });
document.addEventListener("load", check, true);
"""


@pytest.mark.parametrize("path", ["/", "/plan.html?start=24&goal=20&object=pen&k=3"])
def test_the_page_shows_its_content_before_the_view_and_time_to_first_hand(
    browser: Browser, watch: PageWatch, lab: Lab, path: str
) -> None:
    page = open_page(browser, watch, width=1366, height=768)
    try:
        page.add_init_script(MILESTONES)
        started = time.monotonic()
        page.goto(lab.page_url(path))
        page.locator("#hand[data-ready='true']").wait_for()
        first_hand = None  # the first screenshot of the 3D view with the hand's skin in it
        while first_hand is None and time.monotonic() - started < PATIENCE_SECONDS:
            box = page.locator("#hand .viewer-frame").bounding_box()
            shot = ARTIFACTS / "view3d-first-hand.png"
            page.screenshot(path=str(shot), clip=box)
            if shows_framed_hand(pixels(shot)):
                first_hand = time.monotonic() - started
        seen = {name: at / 1000 for name, at in page.evaluate("window.__seen").items()}
        if first_hand is not None:
            seen["first 3D hand (screenshot)"] = first_hand
        report = {name: round(at, 2) for name, at in sorted(seen.items(), key=lambda x: x[1])}
        print(f"\ntime to first hand on {path}: {report}")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        slug = "record" if path == "/" else "plan"
        (ARTIFACTS / f"time-to-first-hand-{slug}.json").write_text(json.dumps(report, indent=1))
        # Order, not time: the page's own content comes first, the view is embedded after it
        # (the placeholder's picture, a server-rendered thumbnail, is reported above).
        assert seen["content"] <= seen["view embedded"] < seen["view ready"], report
        assert page.locator("#hand .viewer-placeholder").is_hidden()
    finally:
        page.close()
