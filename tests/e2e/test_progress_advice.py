"""The Progress page shows when to stop recording and where subjects disagree (issue 7)."""

from __future__ import annotations

import httpx
import pytest
from playwright.sync_api import sync_playwright

from tests.conftest import make_token
from tests.server import running_server

pytestmark = pytest.mark.e2e

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def test_progress_page_shows_stopping_advice_and_disagreement(database_url: str) -> None:
    token = make_token(database_url, "admin")
    with running_server(database_url) as server:
        headers = {"Authorization": f"Bearer {token}"}
        for subject, sequence in [("A", [24, 14]), ("B", [24, 13, 14])]:
            response = httpx.post(f"{server.base_url}/api/v1/demonstrations", headers=headers,
                                  json={"object": "ball", "sequence": sequence,
                                        "subject": subject})
            assert response.status_code == 201
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path="/usr/bin/chromium",
                                                 args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            errors: list[str] = []
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.goto(f"{server.base_url}/progress.html?object=ball#token={token}")
            page.wait_for_selector("body[data-loaded]", timeout=30000)
            advice = page.locator("#advice").inner_text()
            agreement = page.locator("#agreement").inner_text()
            browser.close()
    assert "Keep recording" in advice and "2 demonstrations by 2 subject(s)" in advice
    assert "24 → 14" in agreement
    assert errors == []
