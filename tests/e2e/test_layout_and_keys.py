"""The Record page's layout and keys in a real browser: the query, the sequence and
the Record button on screen at laptop sizes while grasps are picked, keys shown on the buttons
and working, the palette one Tab stop with arrow keys, ruled-out grasps marked readably."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Locator, Page, expect

from tests.e2e.conftest import (
    Lab,
    add_grasps,
    choose_object,
    ruled_out,
    screenshot,
    shown_query,
    view_session,
)

pytestmark = pytest.mark.e2e


def _box(locator: Locator) -> dict[str, float]:
    box = locator.bounding_box()
    assert box is not None, f"{locator} is not displayed"
    return box


def _on_screen(page: Page, selector: str) -> bool:
    box, size = _box(page.locator(selector)), page.viewport_size
    assert size is not None
    return (box["y"] >= 0 and box["y"] + box["height"] <= size["height"]
            and box["x"] >= 0 and box["x"] + box["width"] <= size["width"])


def test_query_sequence_and_record_button_stay_on_screen(laptop: Page, lab: Lab) -> None:
    page = laptop
    size = page.viewport_size
    assert size is not None
    page.goto(lab.page_url("/"))
    _, start, _ = shown_query(page)
    view_session(page)
    parts = ["#query", "#sequence", "#submit", "#hand .viewer-frame", "#grasp-search"]
    assert [p for p in parts if not _on_screen(page, p)] == []
    before = {part: _box(page.locator(part)) for part in parts}
    # Pick the grasp at the end of the palette by a click (not the start: that is a hold):
    # only the palette scrolls.
    last = page.locator(f"#palette .grasp:not([data-grasp='{start}'])").last
    last.click()
    expect(page.locator("#sequence li")).to_have_count(2)
    assert page.evaluate("window.scrollY") == 0
    assert [p for p in parts if not _on_screen(page, p)] == []
    # Nothing scrolled: what does not grow with the sequence is where it was.
    after = {part: _box(page.locator(part)) for part in ("#query", "#hand .viewer-frame",
                                                         "#grasp-search")}
    moved = {p: (before[p]["y"], after[p]["y"]) for p in after if after[p]["y"] != before[p]["y"]}
    assert moved == {}
    shown = sum(_on_screen(page, f"#palette .grasp[data-grasp='{g}']") for g in range(1, 34))
    if size["width"] >= 1366:
        # Over half the palette without scrolling.
        assert shown >= 18, f"only {shown} of 33 grasps on screen"
    screenshot(page, f"record-{size['width']}x{size['height']}")


def test_keys_are_shown_on_the_buttons_and_press_them(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    start, goal = choose_object(page, "bottle")
    keys = {"#undo": "Backspace", "#clear": "Alt+C", "#skip-query": "Alt+N",
            "#show-start": "Alt+S", "#show-goal": "Alt+G", "#submit": "Control+Enter"}
    for selector, chord in keys.items():
        button = page.locator(selector)
        expect(button).to_have_attribute("aria-keyshortcuts", chord)
        expect(button.locator("kbd")).to_be_visible()
    expect(page.locator("#submit kbd")).to_have_text("Ctrl+Enter")
    expect(page.locator("#undo kbd")).to_have_text("⌫")
    caption = page.locator(".viewer-caption")  # what the hand shows, from its session
    page.locator("#grasp-search").focus()
    page.keyboard.press("Alt+G")
    expect(caption).to_contain_text(f"({goal}), ")  # "Name (goal), object."
    page.keyboard.press("Alt+S")
    expect(caption).to_contain_text(f"({start}), ")
    add_grasps(page, [goal])
    expect(page.locator("#sequence li")).to_have_count(2)
    page.keyboard.press("Backspace")  # in the empty search: undo the last grasp
    expect(page.locator("#sequence li")).to_have_count(1)
    page.fill("#grasp-search", "12")
    page.keyboard.press("Backspace")  # with text in the search: only the text
    expect(page.locator("#grasp-search")).to_have_value("1")
    expect(page.locator("#sequence li")).to_have_count(1)
    page.fill("#grasp-search", "")
    add_grasps(page, [goal])
    page.keyboard.press("Alt+C")  # clears back to the start grasp
    expect(page.locator("#sequence li.chip")).to_have_count(1)
    expect(page.locator(f"#sequence li.chip.start[data-grasp='{start}']")).to_have_count(1)
    page.keyboard.press("Alt+N")  # asks why; the default is no reason, nothing stored
    page.click("#skip-dialog button.primary")
    page.wait_for_function(
        "([s, g]) => { const q = document.querySelector('#query');"
        " return q.dataset.start !== s || q.dataset.goal !== g; }", arg=[str(start), str(goal)])
    _, start, goal = shown_query(page)
    page.fill("#subject", "E2E-keys")
    add_grasps(page, [goal])
    page.locator("#subject").focus()
    page.keyboard.press("Control+Enter")  # records from a text field too
    expect(page.locator("#result")).to_contain_text("Recorded demonstration #")


def test_the_palette_is_one_tab_stop_moved_by_arrow_keys(page: Page, lab: Lab) -> None:
    page.goto(lab.page_url("/"))
    shown_query(page)
    grasps = page.locator("#palette .grasp")
    expect(page.locator("#palette .grasp[tabindex='0']")).to_have_count(1)
    page.locator("#grasp-search").focus()
    page.keyboard.press("Tab")
    focused = "document.activeElement.dataset.grasp ?? null"
    first = grasps.first.get_attribute("data-grasp")
    assert page.evaluate(focused) == first
    page.keyboard.press("Tab")  # one Tab stop: the next Tab leaves the 33 grasps
    assert page.evaluate(focused) is None
    page.keyboard.press("Shift+Tab")
    assert page.evaluate(focused) == first
    order = [b.get_attribute("data-grasp") for b in grasps.all()]
    page.keyboard.press("ArrowRight")
    assert page.evaluate(focused) == order[1]
    page.keyboard.press("ArrowLeft")
    assert page.evaluate(focused) == order[0]
    top = _box(grasps.first)
    page.keyboard.press("ArrowDown")  # the grasp below, in the next row
    below = page.locator("#palette .grasp:focus")
    assert _box(below)["y"] > top["y"] and abs(_box(below)["x"] - top["x"]) < top["width"] / 2
    page.keyboard.press("ArrowUp")
    assert page.evaluate(focused) == order[0]
    page.keyboard.press("End")
    assert page.evaluate(focused) == order[-1]
    expect(page.locator("#palette .grasp[tabindex='0']")).to_have_attribute(
        "data-grasp", str(order[-1]))  # Tab comes back to where the arrows left it
    page.keyboard.press("Enter")
    expect(page.locator("#sequence li").last).to_have_attribute("data-grasp", str(order[-1]))
    page.keyboard.press("Home")
    assert page.evaluate(focused) == order[0]


def _relative_luminance(rgb: tuple[int, int, int]) -> float:
    def channel(value: int) -> float:
        c = value / 255
        return c / 12.92 if c <= 0.03928 else ((c + 0.055) / 1.055) ** 2.4
    r, g, b = (channel(v) for v in rgb)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def contrast(a: tuple[int, int, int], b: tuple[int, int, int]) -> float:
    """The WCAG contrast ratio of two colours."""
    light, dark = sorted((_relative_luminance(a), _relative_luminance(b)), reverse=True)
    return (light + 0.05) / (dark + 0.05)


def test_ruled_out_grasps_are_marked_readably_and_not_by_colour_alone(
    page: Page, lab: Lab
) -> None:
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "ball")
    page.locator("#query[data-object='ball']").wait_for()
    out = sorted(ruled_out(lab, "ball"))
    tile = page.locator(f"#palette .grasp[data-grasp='{out[0]}']")
    expect(tile).to_have_class(re.compile(r"\binfeasible\b"))
    # The hatching: its stripes against the white between them, and the tile's own background.
    image = tile.evaluate("b => getComputedStyle(b).backgroundImage")
    stripes = {tuple(int(v) for v in found)
               for found in re.findall(r"rgb\((\d+), (\d+), (\d+)\)", image)}
    assert len(stripes) >= 2, image
    assert max(contrast(a, b) for a in stripes for b in stripes) >= 3.0, stripes
    # Not colour alone: a visible mark, and the name says it.
    expect(tile.locator(".ruled-out")).to_be_visible()
    expect(tile).to_have_accessible_name(re.compile("not expected with this object"))
    allowed = next(g for g in range(1, 34) if g not in out)
    plain = page.locator(f"#palette .grasp[data-grasp='{allowed}']")
    expect(plain.locator(".ruled-out")).to_be_hidden()
    screenshot(tile, "palette-ruled-out-tile")
