"""The operator's pages (app/api/routes/pages.py): each at the URL it has always had, in the one
layout, with the site header drawn on the server and the page itself marked."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient

PAGES = [("/", "Record", "record.js"), ("/index.html", "Record", "record.js"),
         ("/plan.html", "Plan", "plan.js"), ("/progress.html", "Progress", "progress.js"),
         ("/data.html", "Data", "data.js"), ("/expert.html", "Expert", "expert.js")]


@pytest.mark.parametrize(("path", "name", "script"), PAGES)
def test_each_page_is_its_body_in_the_shared_layout(anonymous_client: TestClient, path: str,
                                                    name: str, script: str) -> None:
    page = anonymous_client.get(path)
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    html = page.text
    assert html.startswith("<!doctype html>") and html.rstrip().endswith("</html>")
    assert f"<title>{name} · inhand</title>" in html
    assert f'<script type="module" src="/js/{script}"></script>' in html
    assert re.findall(r'<a href="([^"]+)" aria-current="page">([^<]+)</a>', html) == [
        ("/" if name == "Record" else path, name)]
    assert html.count('id="token-button"') == 1 and html.count('<main id="main"') == 1
    assert "{%" not in html and "{{" not in html


def test_the_record_page_keeps_its_own_header_part(anonymous_client: TestClient) -> None:
    html = anonymous_client.get("/").text
    assert '<body class="record-page">' in html
    header = html[html.index('<header class="site">'):html.index("</header>")]
    assert header.index("</nav>") < header.index('id="session-progress"') < header.index(
        'id="token-button"')


def test_the_css_and_js_stay_files_and_the_templates_are_not_served(
        anonymous_client: TestClient) -> None:
    assert anonymous_client.get("/css/app.css").headers["content-type"].startswith("text/css")
    assert anonymous_client.get("/js/ui.js").status_code == 200
    assert anonymous_client.get("/layout.html").status_code == 404
    assert anonymous_client.head("/plan.html").status_code == 200
