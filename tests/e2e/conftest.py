"""A real `inhand serve` (API, pages and the viser viewer) on free loopback ports with a
temporary SQLite lab, and Debian's chromium driven by Playwright.

Screenshots go to artifacts/e2e/ (git-ignored). Every page must load nothing from outside the
machine: the browser resolves no host but 127.0.0.1, and a request to any other fails the test.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import Browser, Locator, Page, Playwright, sync_playwright
from playwright.sync_api import Error as PlaywrightError

from app.config import PROJECT_ROOT
from tests.viewer.clients import free_port

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=angle", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]
ARTIFACTS = PROJECT_ROOT / "artifacts" / "e2e"
LOOPBACK = re.compile(r"^(https?|wss?)://127\.0\.0\.1[:/]|^(data|blob|about):")


@dataclass
class Lab:
    """The running server: its address, the admin token it printed, an API client."""

    base_url: str
    viewer_port: int
    token: str
    api: httpx.Client
    log: Path

    def page_url(self, path: str = "/") -> str:
        """A page of the lab, carrying the token the way `inhand serve` prints it."""
        return f"{self.base_url}{path}#token={self.token}"


@pytest.fixture(scope="session")
def lab(sqlite_template: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Lab]:
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: `make browser` installs Debian's chromium")
    home = tmp_path_factory.mktemp("e2e-lab")
    database = home / "lab.db"
    shutil.copyfile(sqlite_template, database)
    port, viewer_port = free_port(), free_port()
    log = home / "serve.log"
    env = dict(os.environ, INHAND_CACHE_DIR=str(home / "cache"), PYTHONUNBUFFERED="1")
    with log.open("wb") as out:
        process = subprocess.Popen(
            [sys.executable, "-c", "from app.cli import main; main()", "serve",
             "--port", str(port), "--viewer-port", str(viewer_port),
             "--database-url", f"sqlite:///{database}"],
            env=env, stdout=out, stderr=subprocess.STDOUT, cwd=PROJECT_ROOT)
    base_url = f"http://127.0.0.1:{port}"
    try:
        token = _wait_until_up(process, log, base_url)
        with httpx.Client(base_url=f"{base_url}/api/v1", timeout=30,
                          headers={"Authorization": f"Bearer {token}"}) as api:
            yield Lab(base_url, viewer_port, token, api, log)
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _wait_until_up(process: subprocess.Popen[bytes], log: Path, base_url: str) -> str:
    """The admin token from the printed link, once /healthz answers."""
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"inhand serve exited:\n{log.read_text()}")
        found = re.search(r"#token=(\S+)", log.read_text())
        if found:
            try:
                if httpx.get(f"{base_url}/api/v1/healthz", timeout=2).status_code == 200:
                    return found.group(1)
            except httpx.HTTPError:
                pass
        time.sleep(0.2)
    raise RuntimeError(f"inhand serve did not come up:\n{log.read_text()}")


# Per module, not per session: a test module that starts its own sync_playwright() cannot run
# while another one is open in the same thread.
@pytest.fixture(scope="module")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as driver:
        yield driver


@pytest.fixture(scope="module")
def browser(playwright: Playwright) -> Iterator[Browser]:
    browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield browser
    browser.close()


@dataclass
class PageWatch:
    """What a page did that it should not: requests off the machine, script errors."""

    outside: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def open_page(browser: Browser, watch: PageWatch, *, width: int = 1280,
              height: int = 800) -> Page:
    """A fresh tab (own sessionStorage) whose off-machine requests are refused and recorded."""
    page = browser.new_page(viewport={"width": width, "height": height})
    # Recorded, not intercepted: a page.route handler runs only while the test thread is inside
    # a Playwright call, so it would hold the page's requests while a test polls the API. The
    # browser's resolver (CHROMIUM_ARGS) already fails every host but 127.0.0.1.
    page.on("request", lambda request: None if LOOPBACK.match(request.url)
            else watch.outside.append(request.url))
    page.on("pageerror", lambda error: watch.errors.append(str(error)))
    return page


@pytest.fixture
def watch() -> Iterator[PageWatch]:
    watch = PageWatch()
    yield watch
    assert watch.outside == [], f"pages reached outside the machine: {watch.outside}"
    assert watch.errors == [], f"script errors: {watch.errors}"


@pytest.fixture
def page(browser: Browser, watch: PageWatch) -> Iterator[Page]:
    page = open_page(browser, watch)
    yield page
    page.close()


def screenshot(target: Page | Locator, name: str) -> Path:
    """Save a screenshot of the page (or an element) under artifacts/e2e/. Chromium's
    software compositor now and then answers "Unable to capture screenshot" while the 3D view
    draws a frame: that is tried once more, a moment later."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    try:
        target.screenshot(path=str(path))
    except PlaywrightError as error:
        if "Unable to capture screenshot" not in str(error):
            raise
        time.sleep(1.0)
        target.screenshot(path=str(path))
    return path


def pixels(path: Path) -> np.ndarray:
    """An image file as an (H, W, 3) float array."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def tab_to(page: Page, selector: str, limit: int = 120) -> None:
    """Press Tab until the element matching `selector` has the focus (keyboard only)."""
    for _ in range(limit):
        if page.evaluate("(s) => document.activeElement?.matches(s) ?? false", selector):
            return
        page.keyboard.press("Tab")
    raise AssertionError(f"Tab never reached {selector}")


def view_session(page: Page, selector: str = "#hand") -> str:
    """The viewer session of the page's 3D view, once its client has connected."""
    view = page.locator(f"{selector}[data-connected='true']")
    view.wait_for(timeout=150_000)  # software WebGL on a loaded machine: minutes, at worst
    return str(view.get_attribute("data-session"))


def rendered_view(page: Page, name: str, *, timeout: float = 45.0) -> np.ndarray:
    """Screenshot the 3D view, once its stand-in picture is gone, until the hand shows (WebGL
    in SwiftShader takes real time)."""
    page.locator("#hand[data-ready='true']").wait_for(timeout=90_000)
    deadline = time.monotonic() + timeout
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    while True:
        # A clip of the page, not an element screenshot: that waits for the element to be
        # "stable" over animation frames, which a page busy with software WebGL rarely gives.
        page.screenshot(path=str(path), clip=page.locator("#hand .viewer-frame").bounding_box())
        image = pixels(path)
        skin = skin_share(image)
        if skin > 0.01 or time.monotonic() > deadline:
            return image
        time.sleep(1.0)


def skin_share(image: np.ndarray) -> float:
    """The share of pixels in the hand's skin tones (the URDF's skin material, shaded)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return float(((r > g + 15) & (g > b + 5) & (r > 120) & (r - b > 35)).mean())


def assert_no_sideways_scroll(page: Page) -> None:
    """The page fits its viewport's width (no horizontal scroll bar)."""
    overflow = page.evaluate(
        "document.documentElement.scrollWidth - document.documentElement.clientWidth")
    assert overflow <= 0, f"{page.url} scrolls sideways by {overflow}px"


def add_grasps(page: Page, grasps: list[int]) -> None:
    """Add grasps to the observed sequence by typing their numbers in the palette search."""
    for grasp in grasps:
        page.fill("#grasp-search", str(grasp))
        page.press("#grasp-search", "Enter")


def choose_object(page: Page, object_id: str) -> tuple[int, int]:
    """Choose the Record page's object and wait until the page shows the query leased for that
    choice: (start, goal). Waiting for any query of the object is not enough: the page's first
    query (any object) may be of this object and is then replaced by the choice's own."""
    page.locator("#query[data-start]").wait_for()
    with page.expect_response(
        lambda r: r.url.endswith("/queries/claim") and r.request.method == "POST"
        and (r.request.post_data_json or {}).get("object") == object_id) as answer:
        page.select_option("#object-choice", object_id)
    query = answer.value.json()["query"]
    page.locator(f"#query[data-object='{object_id}'][data-start='{query['start']}']"
                 f"[data-goal='{query['goal']}']").wait_for()
    return int(query["start"]), int(query["goal"])


def shown_query(page: Page) -> tuple[str, int, int]:
    """The Record page's query once shown: object, start and goal."""
    query = page.locator("#query[data-start]")
    query.wait_for()
    return (str(query.get_attribute("data-object")), int(query.get_attribute("data-start")),
            int(query.get_attribute("data-goal")))


def marked_grasps(page: Page) -> set[int]:
    """The grasps the Record page's palette marks as ruled out."""
    return {int(str(b.get_attribute("data-grasp")))
            for b in page.locator("#palette .grasp.infeasible").all()}


def ruled_out(lab: Lab, object_id: str) -> set[int]:
    """The grasps the lab rules out for an object."""
    objects = lab.api.get("/objects").json()
    return set(next(o["infeasible_grasps"] for o in objects if o["id"] == object_id))
