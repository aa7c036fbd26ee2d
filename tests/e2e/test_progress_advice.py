"""The Progress page shows when to stop recording and where subjects disagree."""

from __future__ import annotations

import pytest
from playwright.sync_api import Page

from tests.e2e.conftest import Lab

pytestmark = pytest.mark.e2e


def test_progress_page_shows_stopping_advice_and_disagreement(lab: Lab, page: Page) -> None:
    query = lab.api.get("/queries/next", params={"object": "bottle"}).json()
    plans = lab.api.get("/plan", params={"start": query["start"], "goal": query["goal"],
                                                "object": "bottle", "k": 2}).json()["sequences"]
    for subject, planned in zip(("advice-A", "advice-B"), plans):
        response = lab.api.post("/demonstrations", json={
            "object": "bottle", "sequence": planned["grasps"], "subject": subject})
        assert response.status_code == 201
    page.goto(lab.page_url("/progress.html?object=bottle"))
    page.wait_for_selector("body[data-loaded]")
    advice = page.locator("#advice").inner_text()
    assert ("Keep recording" in advice or "Stop" in advice) and "subject(s) so far" in advice
    stopping = lab.api.get("/progress", params={"object": "bottle"}).json()[0]["stopping"]
    if not stopping["stop"] and stopping["best_query"]:
        # Said plainly: what one recording flips on its own, what the next batch does together.
        assert "on its own" in advice and f"the next {stopping['batch_size']} recordings" in advice
        assert "of the generated plans, the next batch" not in advice
    agreement = page.locator("#agreement").inner_text()
    assert f"{query['start']} → {query['goal']}" in agreement


def test_the_record_queue_and_the_progress_advice_name_the_same_query(
    lab: Lab, page: Page
) -> None:
    # The Progress page and the queue both rank by the lab's query_strategy setting. The lab is
    # shared by the browser tests: the mug handle is an object no other one leases, so the
    # queue's best query is not held by another station.
    strategy = lab.api.get("/settings").json()["query_strategy"]
    page.goto(lab.page_url("/"))
    page.select_option("#object-choice", "mug_handle")
    query = page.locator("#query[data-object='mug_handle']")
    query.wait_for()
    queued = f"{query.get_attribute('data-start')} → {query.get_attribute('data-goal')}"
    assert page.locator("#query-strategy").inner_text() == strategy
    page.goto(lab.page_url("/progress.html?object=mug_handle"))
    page.wait_for_selector("body[data-loaded]")
    advice = page.locator("#advice").inner_text()
    assert f"the queue's next query ({queued}, chosen by {strategy})" in advice, advice[-400:]
