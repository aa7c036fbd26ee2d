"""The operator's pages: each a child of app/templates/layout.html (the head and the header)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from app.resources import TEMPLATES_DIR


@dataclass(frozen=True, kw_only=True)
class Page:
    """One page: where it is served, its template, its name in the title and the site header."""

    path: str
    template: str
    name: str
    script: str
    body_class: str | None = None
    aliases: tuple[str, ...] = ()


#: The pages in the order the site header lists them.
PAGES = (
    Page(path="/", template="index.html", name="Record", script="record.js",
         body_class="record-page", aliases=("/index.html",)),
    Page(path="/plan.html", template="plan.html", name="Plan", script="plan.js"),
    Page(path="/progress.html", template="progress.html", name="Progress", script="progress.js"),
    Page(path="/data.html", template="data.html", name="Data", script="data.js"),
    Page(path="/expert.html", template="expert.html", name="Expert", script="expert.js"),
)

templates = Jinja2Templates(directory=TEMPLATES_DIR)
router = APIRouter(include_in_schema=False)


def _renderer(page: Page) -> Callable[[Request], HTMLResponse]:
    """The route answering `page`: its template, told which page it is and which others exist."""

    def render(request: Request) -> HTMLResponse:
        return templates.TemplateResponse(request, page.template, {"page": page, "pages": PAGES})

    render.__doc__ = f"The {page.name} page."
    return render


for _page in PAGES:
    for _path in (_page.path, *_page.aliases):
        router.add_api_route(_path, _renderer(_page), methods=["GET", "HEAD"],
                             response_class=HTMLResponse, name=f"{_page.name.lower()}_page")
