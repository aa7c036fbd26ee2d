"""Where the shipped folders are: inside the installed package, else at the repository's top.

A wheel carries static/, migrations/ and seed_data/ inside the package (app/static, ...; see
pyproject.toml); a clone keeps them at the top level beside app/, where a developer edits them.
The pages' templates are part of the package itself (app/templates).
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def shipped(folder: str) -> Path:
    """The packaged copy of a top-level folder if this is an installed wheel, else the clone's."""
    packaged = PACKAGE_DIR / folder
    return packaged if packaged.is_dir() else PACKAGE_DIR.parent / folder


#: The operator's pages' CSS and JS modules, served as files.
STATIC_DIR = shipped("static")
#: The operator's pages: a Jinja2 layout and a child template a page.
TEMPLATES_DIR = PACKAGE_DIR / "templates"
#: The Alembic migrations (env.py and versions/).
MIGRATIONS_DIR = shipped("migrations")
#: The reviewed seed facts, the hand model among them.
SEED_DIR = shipped("seed_data")
