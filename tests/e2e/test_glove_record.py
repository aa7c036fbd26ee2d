"""The Record page with a data-glove recording: the proposed sequence fills the observed-sequence
strip, each grasp shows its alternatives, one click swaps, and the demonstration keeps the
recording's stream id."""

from __future__ import annotations

import hashlib

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import Lab, screenshot, submit_confirmed
from tests.glove_streams import csv_text, posture_stream

pytestmark = pytest.mark.e2e


def test_a_glove_recording_proposes_the_sequence_and_one_click_swaps(page: Page, lab: Lab):
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "ball")
    page.locator("#query[data-object='ball']").wait_for()
    page.fill("#subject", "E2E-glove")
    text = csv_text(posture_stream([24, 14, 27], noise_deg=3.0, seed=1)).encode()
    page.set_input_files("#glove-file", files=[
        {"name": "take.csv", "mimeType": "text/csv", "buffer": text}])

    page.locator("#glove-status[data-state='proposed']").wait_for()
    chips = page.locator("#sequence li.proposed")
    expect(chips).to_have_count(3)
    assert [chips.nth(k).get_attribute("data-grasp") for k in range(3)] == ["24", "14", "27"]
    expect(page.locator("#glove-status")).to_contain_text("Proposed from take.csv: 3 grasp(s)")
    first = chips.nth(0)
    expect(first.locator(".confidence")).to_contain_text("%")
    expect(first.locator("button.alternative")).to_have_count(3)
    alternative = first.locator("button.alternative").first
    other = alternative.get_attribute("data-grasp")
    alternative.click()  # one click swaps...
    expect(chips.nth(0)).to_have_attribute("data-grasp", str(other))
    chips.nth(0).locator("button.alternative[data-grasp='24']").click()  # ...and one swaps back
    expect(chips.nth(0)).to_have_attribute("data-grasp", "24")
    screenshot(page, "record-glove")

    submit_confirmed(page)
    result = page.locator("#result[data-id]")
    expect(result).to_contain_text("Recorded demonstration #")
    recorded = lab.api.get(f"/demonstrations/{result.get_attribute('data-id')}").json()
    assert recorded["sequence"] == [24, 14, 27] and recorded["subject"] == "E2E-glove"
    assert recorded["stream_id"] == "sha256:" + hashlib.sha256(text).hexdigest()
    expect(page.locator("#glove-status")).to_have_text("")  # the next query starts afresh


def test_a_recording_that_cannot_be_read_says_why_and_changes_nothing(page: Page, lab: Lab):
    page.goto(lab.page_url("/"))
    page.locator("#query[data-start]").wait_for()
    before = page.locator("#sequence li").count()
    page.set_input_files("#glove-file", files=[
        {"name": "broken.csv", "mimeType": "text/csv", "buffer": b"t,FFJ3\n0,0.1\n0.1,x\n"}])
    page.locator("#glove-status[data-state='failed']").wait_for()
    expect(page.locator("#glove-status")).to_contain_text("broken.csv: 'x' is not a number")
    expect(page.locator("#sequence li")).to_have_count(before)
