"""The package as a user installs it: the wheel, in a fresh venv, serving the lab from an empty
folder (static/, migrations/ and seed_data/ travel inside the wheel)."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import httpx
import pytest

from tests.server import running_server

pytestmark = pytest.mark.slow

REPOSITORY = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fresh_install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment holding the wheel built from this checkout; returns its bin/.

    Its dependencies are those of the environment running the tests, made visible by a .pth
    file: installing them again would download the same wheels, and a .pth line adds a folder
    to sys.path without running that folder's own .pth files (this checkout's editable install
    among them), so `app` is imported from the wheel alone."""
    root = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                    "--wheel-dir", str(root), str(REPOSITORY)], check=True)
    (wheel,) = root.glob("inhand-*.whl")
    environment = root / "venv"
    venv.create(environment, with_pip=False)
    python = environment / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                    "--no-deps", "--quiet", str(wheel)], check=True)
    site_packages = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        check=True, capture_output=True, text=True).stdout.strip()
    Path(site_packages, "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    return environment / "bin"


def test_the_wheel_carries_the_package_and_its_folders(fresh_install: Path,
                                                        tmp_path: Path) -> None:
    found = subprocess.run(
        [str(fresh_install / "python"), "-c",
         "import app, app.resources as r; print(app.__file__); "
         "print(r.STATIC_DIR, r.TEMPLATES_DIR, r.MIGRATIONS_DIR, r.SEED_DIR, sep='\\n')"],
        cwd=tmp_path, check=True, capture_output=True, text=True).stdout.split()
    package = Path(found[0]).parent
    assert package.is_relative_to(fresh_install.parent)
    assert [Path(p) for p in found[1:]] == [package / "static", package / "templates",
                                             package / "migrations", package / "seed_data"]
    shown = subprocess.run([str(fresh_install / "inhand"), "--version"], cwd=tmp_path,
                           check=True, capture_output=True, text=True).stdout
    assert shown == "inhand 0.1.0\n"


def test_the_installed_lab_serves_from_an_empty_folder(fresh_install: Path,
                                                       tmp_path: Path) -> None:
    folder = tmp_path / "empty"
    folder.mkdir()
    with running_server("sqlite:///inhand.db", inhand_script=fresh_install / "inhand",
                        cwd=folder, viewer=True,
                        env={"INHAND_CACHE_DIR": str(tmp_path / "cache")}) as server:
        record_page = httpx.get(f"{server.base_url}/", timeout=30)
        assert record_page.status_code == 200
        assert "<title>Record · inhand</title>" in record_page.text
        script = httpx.get(f"{server.base_url}/js/record.js", timeout=30)
        assert script.status_code == 200
        plan = httpx.get(f"{server.base_url}/api/v1/plan",
                         params={"start": 24, "goal": 20, "object": "pen", "k": 3}, timeout=30)
        assert plan.status_code == 200
        sequences = plan.json()["sequences"]
        assert sequences and all(s["grasps"][0] == 24 and s["grasps"][-1] == 20
                                 for s in sequences)
    assert (folder / "inhand.db").is_file()
