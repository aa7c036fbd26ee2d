"""The Record page's layout at the two laptop sizes, in a real browser: the 3D view the
operator watches all day is the largest thing on the page, the palette's rows show without
scrolling, and a new query never shows the old one's pictures or caption beside its labels."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from playwright.sync_api import Page, Route, expect

from tests.e2e.conftest import (
    ARTIFACTS,
    Lab,
    changed_share,
    choose_object,
    pixels,
    screenshot,
    shown_query,
    view_session,
)

pytestmark = pytest.mark.e2e

#: The panels of the Record page that share its screen with the 3D view.
PANELS = [".query-card", ".sequence-card", ".palette-card"]

#: Which elements are shown whole without scrolling: inside the viewport and inside the
#: visible box of every scrolling ancestor (a palette row below its box's fold is not).
SHOWN_WHOLE = """(elements) => elements.map((element) => {
  const box = element.getBoundingClientRect();
  if (box.height === 0 || box.top < 0 || box.bottom > innerHeight + 0.5) return false;
  for (let parent = element.parentElement; parent; parent = parent.parentElement) {
    if (!/(auto|scroll|hidden)/.test(getComputedStyle(parent).overflowY)) continue;
    const clip = parent.getBoundingClientRect();
    if (box.top < clip.top - 0.5 || box.bottom > clip.top + parent.clientHeight + 0.5) {
      return false;
    }
  }
  return true;
})"""


def _size(page: Page) -> str:
    size = page.viewport_size or {}
    return f"{size.get('width')}x{size.get('height')}"


def _boxes(page: Page, selectors: list[str]) -> dict[str, dict[str, float]]:
    """The width and height of each element, measured at one moment."""
    return dict(zip(selectors, page.evaluate("""(selectors) => selectors.map((selector) => {
      const box = document.querySelector(selector).getBoundingClientRect();
      return { width: box.width, height: box.height };
    })""", selectors), strict=True))


def test_the_3d_view_is_the_largest_thing_on_the_record_page(laptop: Page, lab: Lab) -> None:
    page = laptop
    page.goto(lab.page_url("/"))
    shown_query(page)
    boxes = _boxes(page, ["#hand .viewer-frame", *PANELS])
    view = boxes.pop("#hand .viewer-frame")
    height = (page.viewport_size or {})["height"]
    panels = {panel: box["width"] * box["height"] for panel, box in boxes.items()}
    print(f"{_size(page)}: the view {view['width']:.0f}x{view['height']:.0f} px,"
          f" panels {({p: round(a) for p, a in panels.items()})} px²")
    screenshot(page, f"record-layout-{_size(page)}")
    # Near half the screen's height or more (a palette under it below 1320px), and more of the
    # screen than any panel beside it.
    assert view["height"] >= 0.4 * height, f"the view is {view['height']:.0f} of {height} px"
    larger = {panel: round(area) for panel, area in panels.items()
              if area >= view["width"] * view["height"]}
    assert larger == {}, f"panels larger than the view ({view['width'] * view['height']:.0f})"


def _shown_whole(page: Page, selector: str) -> list[bool]:
    return [bool(shown) for shown in page.locator(selector).evaluate_all(SHOWN_WHOLE)]


def test_the_palettes_rows_show_without_scrolling(laptop: Page, lab: Lab) -> None:
    page = laptop
    page.goto(lab.page_url("/"))
    shown_query(page)
    precision = "#palette .palette-group[data-category='precision']"
    if (page.viewport_size or {})["width"] >= 1366:
        assert all(_shown_whole(page, "#palette legend, #palette .grasp")), (
            "a palette row is below the fold")
        return
    assert _shown_whole(page, f"{precision} legend") == [True], "the precision heading is hidden"
    tops = page.locator(f"{precision} .grasp").evaluate_all(
        "(tiles) => tiles.map((tile) => tile.getBoundingClientRect().top)")
    shown = _shown_whole(page, f"{precision} .grasp")
    first_row = [seen for top, seen in zip(tops, shown, strict=True) if top == tops[0]]
    assert len(first_row) >= 2, "the precision grasps are one to a row"
    assert all(first_row), "the precision grasps' first row is below the fold"


def _figures(page: Page, name: str) -> list[np.ndarray]:
    """What the query's start and goal pictures show now, as pixels."""
    pictures = []
    for role in ("start", "goal"):
        path = ARTIFACTS / f"{name}-{role}.png"
        page.screenshot(path=str(path),
                        clip=page.locator(f"#show-{role} img").bounding_box())
        pictures.append(pixels(path))
    return pictures


def test_a_new_query_never_shows_the_old_querys_pictures_or_caption(page: Page,
                                                                  lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    choose_object(page, "pen")
    page.wait_for_function("() => [...document.querySelectorAll('#query-grasps img')]"
                           ".every((image) => image.complete && image.naturalWidth > 0)")
    caption = page.locator(".viewer-caption")
    expect(caption).to_contain_text(", pen: ")
    view_session(page)  # the 3D view started: the page answers at once again
    old_caption = caption.inner_text()
    old_figures = _figures(page, "stale-before")
    # The next query's pictures and the hand's answer are held until the page has shown it (a
    # recording and a change of object move to the next query alike).
    held: list[Route] = []
    hold: Callable[[Route], None] = held.append
    page.route("**/thumbnail.png*", hold)
    page.route("**/viewer/sessions/*/play", hold)
    choose_object(page, "ball")
    # The pictures of a pen's grasps (the old ones) are not painted beside the ball's labels.
    still = [changed_share(old, new) < 0.01
             for old, new in zip(old_figures, _figures(page, "stale-held"), strict=True)]
    assert still == [False, False], "the old query's thumbnail shows beside the new labels"
    assert caption.inner_text() != old_caption, "the old query's caption shows under the view"
    # Answered before the handlers go: unrouting hands the requests still held to the browser,
    # which answers them itself (a later continue_ would find them handled).
    for route in held:  # those asked meanwhile are appended, and answered too
        route.continue_()
    page.unroute("**/thumbnail.png*")
    page.unroute("**/viewer/sessions/*/play")
    page.wait_for_function("() => [...document.querySelectorAll('#query-grasps img')]"
                           ".every((image) => image.complete && image.naturalWidth > 0"
                           " && image.checkVisibility({ visibilityProperty: true }))")
    expect(caption).to_contain_text(", ball: ")
