"""The Record and Plan views show the first grasp holding the query's object in the posture
fitted to that pair, the fingers in view, at the two laptop sizes the lab is used at."""

from __future__ import annotations

import time

import numpy as np
import pytest
from playwright.sync_api import Browser, expect

from app.viewer.postures import held_posture
from tests.e2e.conftest import (
    PATIENCE_SECONDS,
    Lab,
    PageWatch,
    choose_object,
    hand_in_view,
    open_page,
    rendered_view,
    screenshot,
    skin_mask,
    view_session,
)

pytestmark = pytest.mark.e2e

SIZES = [(1366, 768), (1024, 700)]


def _shown(lab: Lab, session: str, object_id: str, grasp_id: int) -> dict:
    """The session's status once it shows that grasp holding that object."""
    deadline = time.monotonic() + PATIENCE_SECONDS
    while True:
        status = lab.api.get(f"/viewer/sessions/{session}").json()
        command = status["command"]
        if command["object"] == object_id and command["grasps"][:1] == [grasp_id]:
            return status
        assert time.monotonic() < deadline, f"the view never showed {object_id}-{grasp_id}"
        time.sleep(0.2)


def _ball_share(image: np.ndarray) -> float:
    """The share of pixels in the ball's yellow-green, however pale the translucent ball is
    drawn (green at least red's, above blue), which the skin's tones (red over green) are not."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    span = image.max(axis=2) - image.min(axis=2)
    return float(((g >= r - 12) & (g > b) & (span >= 25) & ~skin_mask(image)).mean())


def _holds_in_view(image: np.ndarray) -> bool:
    """Whether the picture shows the hand framed, its fingers in view, and the ball."""
    return hand_in_view(image).framed and _ball_share(image) > 0.004


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_the_plan_view_shows_the_start_grasp_holding_the_object(
    browser: Browser, watch: PageWatch, lab: Lab, width: int, height: int
) -> None:
    page = open_page(browser, watch, width=width, height=height)
    try:
        page.goto(lab.page_url("/plan.html?start=11&goal=26&object=ball&k=1"))
        _shown(lab, view_session(page), "ball", 11)
        assert held_posture(11, "ball") is not None  # the pair has a fitted posture
        image = rendered_view(page, f"held-plan-ball-11-{width}x{height}",
                              until=_holds_in_view)
        expect(page.locator("#hand .viewer-caption")).to_contain_text("Power Sphere (11), ball")
        assert _holds_in_view(image)
        screenshot(page, f"held-plan-page-{width}x{height}")
    finally:
        page.close()


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_the_record_view_shows_the_query_start_holding_its_object(
    browser: Browser, watch: PageWatch, lab: Lab, width: int, height: int
) -> None:
    page = open_page(browser, watch, width=width, height=height)
    try:
        page.goto(lab.page_url("/"))
        start, _goal = choose_object(page, "ball")
        _shown(lab, view_session(page), "ball", start)
        assert held_posture(start, "ball") is not None
        image = rendered_view(page, f"held-record-ball-{start}-{width}x{height}",
                              until=_holds_in_view)
        assert _holds_in_view(image)
        screenshot(page, f"held-record-page-{width}x{height}")
    finally:
        page.close()
