"""A real `inhand serve` (API, pages and the viser viewer) on free loopback ports with a
temporary SQLite lab, and Debian's chromium driven by Playwright.

Screenshots go to artifacts/e2e/ (git-ignored). Every page must load nothing from outside the
machine: the browser resolves no host but 127.0.0.1, and a request to any other fails the test.
"""

from __future__ import annotations

import re
import shutil
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import httpx
import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import (
    Browser,
    BrowserContext,
    FloatRect,
    Locator,
    Page,
    Playwright,
    expect,
    sync_playwright,
)
from playwright.sync_api import Error as PlaywrightError

from tests.server import running_server

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=angle", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts" / "e2e"
#: How long a browser test waits for a condition before it fails (only a failing test waits
#: this long): software WebGL on a machine loaded on every core takes minutes. Every wait, action
#: and `expect` of the browser tests has this one bound (`patient`, and below).
PATIENCE_SECONDS = 240.0
expect.set_options(timeout=PATIENCE_SECONDS * 1000)
#: A tab or a browser profile: what `patient` sets its bound on.
Tab = TypeVar("Tab", Page, BrowserContext)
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
    """One `inhand serve` for every browser test of the session (each test makes what it
    needs, and the lab's state is shared: assert on what a test did, not on totals)."""
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: `make browser` installs Debian's chromium")
    home = tmp_path_factory.mktemp("e2e-lab")
    database = home / "lab.db"
    shutil.copyfile(sqlite_template, database)
    with running_server(f"sqlite:///{database}", inhand_serve=True, viewer=True,
                        env={"INHAND_CACHE_DIR": str(home / "cache")}) as server:
        with httpx.Client(base_url=f"{server.base_url}/api/v1", timeout=30,
                          headers={"Authorization": f"Bearer {server.admin_token}"}) as api:
            yield Lab(server.base_url, server.viewer_port, server.admin_token, api, server.log)


# One driver and one browser for the session (a tab per test): a test module must not start
# a sync_playwright() of its own, which cannot run while this one is open in the same thread.
@pytest.fixture(scope="session")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as driver:
        yield driver


@pytest.fixture(scope="session")
def browser(playwright: Playwright) -> Iterator[Browser]:
    browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield browser
    browser.close()


@dataclass
class PageWatch:
    """What a page did that it should not: requests off the machine, script errors."""

    outside: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def patient(target: Tab) -> Tab:
    """`target` (a tab or a browser profile) waiting up to PATIENCE_SECONDS in every action."""
    target.set_default_timeout(PATIENCE_SECONDS * 1000)
    target.set_default_navigation_timeout(PATIENCE_SECONDS * 1000)
    return target


def open_page(browser: Browser, watch: PageWatch, *, width: int = 1280,
              height: int = 800) -> Page:
    """A fresh tab (own sessionStorage) whose off-machine requests are refused and recorded."""
    page = patient(browser.new_page(viewport={"width": width, "height": height}))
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


@pytest.fixture(params=[(1366, 768), (1024, 700)], ids=lambda size: f"{size[0]}x{size[1]}")
def laptop(request: pytest.FixtureRequest, browser: Browser, watch: PageWatch) -> Iterator[Page]:
    """A fresh tab at each of the two laptop sizes the operator's pages are made for."""
    width, height = request.param
    page = open_page(browser, watch, width=width, height=height)
    yield page
    page.close()


@pytest.fixture
def page(browser: Browser, watch: PageWatch) -> Iterator[Page]:
    page = open_page(browser, watch)
    yield page
    page.close()


def screenshot(target: Page | Locator, name: str) -> Path:
    """Save a screenshot of the page (or an element) under artifacts/e2e/.

    An element is cut out of a screenshot of the viewport, scrolled to it: Playwright's own
    element screenshot first waits for the element to stay still over two frames, which a page
    drawing a 3D view in software on a loaded machine may not give it in time. Chromium's
    software compositor now and then answers "Unable to capture screenshot" while the 3D view
    draws a frame: that is tried once more, a moment later.
    """
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page, clip = (target, None) if isinstance(target, Page) else (target.page, _in_view(target))
    try:
        page.screenshot(path=str(path), clip=clip)
    except PlaywrightError as error:
        if "Unable to capture screenshot" not in str(error):
            raise
        time.sleep(1.0)
        page.screenshot(path=str(path), clip=clip)
    return path


def _in_view(element: Locator) -> FloatRect:
    """The part of the viewport `element` covers once scrolled into view."""
    element.evaluate("e => e.scrollIntoView({block: 'nearest', inline: 'nearest'})")
    box = element.bounding_box()
    assert box is not None, f"{element} is not shown"
    size = element.page.viewport_size or {"width": box["x"] + box["width"],
                                           "height": box["y"] + box["height"]}
    left, top = max(box["x"], 0.0), max(box["y"], 0.0)
    right = min(box["x"] + box["width"], size["width"])
    bottom = min(box["y"] + box["height"], size["height"])
    return {"x": left, "y": top, "width": right - left, "height": bottom - top}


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
    view.wait_for()  # software WebGL on a loaded machine
    return str(view.get_attribute("data-session"))


@dataclass(frozen=True)
class HandInView:
    """The hand's skin in a picture of the 3D view: the share of pixels in its tones, the size
    of their bounding box (its longer side over the picture's shorter one) and the box's
    centre (x, y, in shares of the picture's width and height). Measured in shares of the
    picture, so the same at any size and shape of the view."""

    share: float
    size: float
    centre: tuple[float, float]

    @property
    def framed(self) -> bool:
        """Whether the hand fills a good part of the view, away from its edges: what the
        viewer's framing (app/viewer/framing.py) gives in a view of any size. A hand still
        seen from the start-up camera, or cut by an edge, is not framed."""
        return self.size >= 0.25 and all(0.2 <= c <= 0.8 for c in self.centre)


def skin_mask(image: np.ndarray) -> np.ndarray:
    """Which pixels are in the hand's skin tones: the hue of the URDF's skin and knuckle
    materials (about 22-25 degrees; 18 lit pale from above) at any shade, saturated enough
    to be told from the white background and grey parts. The objects' own colours fall
    outside it: the key's gold (44 degrees), the book's red (3), the ball's yellow-green."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    span = r - b
    hue = 60 * (g - b) / np.maximum(span, 1)  # HSV hue where r >= g >= b
    return (r > g) & (g >= b) & (span >= 0.08 * r) & (r >= 80) & (hue >= 10) & (hue <= 35)


def skin_share(image: np.ndarray) -> float:
    """The share of pixels in the hand's skin tones."""
    return float(skin_mask(image).mean())


def hand_in_view(image: np.ndarray) -> HandInView:
    """Where the hand shows in a picture of the 3D view (nothing: share and size 0). The box
    leaves out the outermost 1% of skin pixels on each side: a stray pixel of skin tone
    (anti-aliasing on an edge) does not stretch it."""
    mask = skin_mask(image)
    rows, columns = np.nonzero(mask)
    if len(rows) == 0:
        return HandInView(0.0, 0.0, (0.5, 0.5))
    height, width = mask.shape
    top, bottom = np.percentile(rows, [1, 99])
    left, right = np.percentile(columns, [1, 99])
    size = max(bottom - top, right - left) / min(height, width)
    centre = ((left + right) / 2 / width, (top + bottom) / 2 / height)
    return HandInView(float(mask.mean()), float(size), (float(centre[0]), float(centre[1])))


def shows_framed_hand(image: np.ndarray) -> bool:
    """Whether a picture of the 3D view shows the hand framed (`HandInView.framed`)."""
    return hand_in_view(image).framed


def drawn_share(image: np.ndarray) -> float:
    """The share of pixels clearly off the view's white background."""
    return float(((255 - image).max(axis=2) > 30).mean())


def changed_share(a: np.ndarray, b: np.ndarray) -> float:
    """The share of pixels that differ clearly between two pictures of one size."""
    return float((np.abs(a - b).max(axis=2) > 40).mean())


def silhouette(image: np.ndarray) -> np.ndarray:
    """Which pixels show anything over the view's white background, however pale: where the
    scene is, whatever its lighting (the first frames are lit paler than later ones)."""
    return (255 - image).max(axis=2) > 10


def moved_share(a: np.ndarray, b: np.ndarray) -> float:
    """The share of pixels inside the scene in one picture and outside it in the other: what
    moved between them, blind to a change of lighting."""
    return float((silhouette(a) != silhouette(b)).mean())


def shows_the_scene(image: np.ndarray) -> bool:
    """Whether the 3D view drew its scene, whatever the object hides: more of it is off the
    white background than its buttons make (about 0.5%; a phone and the hand behind it on
    the Record page's wide strip, about 7%)."""
    return drawn_share(image) > 0.03


def rendered_view(page: Page, name: str, *,
                  until: Callable[[np.ndarray], bool] = shows_framed_hand,
                  steady: bool = False) -> np.ndarray:
    """The picture of the page's 3D view (saved under artifacts/e2e/), once its stand-in
    picture is gone and `until(picture)` holds: by default, once it shows the hand framed;
    if `steady`, once it also equals the picture before it (the camera stopped moving).
    WebGL in SwiftShader draws in its own time, so the view is looked at again until then,
    and the test fails only if it never does within PATIENCE_SECONDS."""
    page.locator("#hand[data-ready='true']").wait_for()
    deadline = time.monotonic() + PATIENCE_SECONDS
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    previous = None
    while True:
        # A clip of the page, not an element screenshot: that waits for the element to be
        # "stable" over animation frames, which a page busy with software WebGL rarely gives.
        page.screenshot(path=str(path), clip=page.locator("#hand .viewer-frame").bounding_box())
        image = pixels(path)
        still = previous is not None and previous.shape == image.shape and changed_share(
            image, previous) < 0.002
        if until(image) and (still or not steady):
            return image
        if time.monotonic() > deadline:
            raise AssertionError(f"the 3D view never became what {until.__name__} asks"
                                 f"{' and steady' if steady else ''} in {PATIENCE_SECONDS} s:"
                                 f" {hand_in_view(image)} ({path})")
        previous = image
        time.sleep(0.5)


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


def submit_confirmed(page: Page) -> None:
    """Press Record, and if the page asks before storing another pair than the query (or a
    grasp ruled out for the object), answer Record it; returns once either is settled."""
    page.click("#submit")
    confirm = page.locator("#mismatch-dialog button[value='record']")
    settled = page.locator("#result[data-id], [data-error-for='sequence']:not([hidden]), "
                           ".form-error:not([hidden])")
    settled.or_(confirm).first.wait_for()
    if confirm.is_visible():
        confirm.click()
