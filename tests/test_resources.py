"""app/resources.py: the packaged copy of a folder when there is one, else the clone's."""

from __future__ import annotations

from pathlib import Path

import pytest

from app import resources


def test_a_clone_finds_the_folders_at_its_top_level() -> None:
    top = Path(__file__).resolve().parents[1]
    assert (resources.STATIC_DIR, resources.TEMPLATES_DIR, resources.MIGRATIONS_DIR,
            resources.SEED_DIR) == (
        top / "static", top / "app" / "templates", top / "migrations", top / "seed_data")


def test_an_installed_package_prefers_its_own_copy(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    package = tmp_path / "site-packages" / "app"
    (package / "static").mkdir(parents=True)
    monkeypatch.setattr(resources, "PACKAGE_DIR", package)
    assert resources.shipped("static") == package / "static"
    assert resources.shipped("migrations") == tmp_path / "site-packages" / "migrations"
