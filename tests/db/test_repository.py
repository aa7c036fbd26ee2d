"""The repository: stored rows read into arrays at their catalog positions, and the revision."""

from __future__ import annotations

from datetime import UTC, datetime

from app.db.engine import session_scope
from app.db.repository import (
    Hyperparameters,
    bump_revision,
    read_counts,
    read_execution_tallies,
    read_hyperparameters,
    read_prior_strength,
    read_revision,
)
from app.db.tables import CountRow, ExecutionRow, PriorStrengthOverrideRow
from app.services.lab.catalog import load_catalog


def test_readers_put_each_row_at_its_catalog_position(database_url: str) -> None:
    now = datetime.now(UTC)
    with session_scope(database_url, write=True) as session:
        session.add_all([
            CountRow(object_id="pen", state=22, goal=29, action=24, count=4),
            CountRow(object_id="pen", state=24, goal=29, action=29, count=0),
            PriorStrengthOverrideRow(object_id="ball", state=0, goal=0, prior_strength=7.0),
            PriorStrengthOverrideRow(object_id="ball", state=24, goal=27, prior_strength=2.0),
            *[ExecutionRow(object_id="ball", from_grasp=24, to_grasp=14, success=success,
                           created_at=now, notes="") for success in (True, True, False)],
        ])
    with session_scope(database_url) as session:
        catalog = load_catalog(session)
        counts = read_counts(session, catalog)
        strength = read_prior_strength(session, catalog, 30.0)
        successes, failures = read_execution_tallies(session, catalog)
    pen, ball = catalog.index_of_object("pen", ()), catalog.index_of_object("ball", ())
    g14, g22, g24, g27, g29 = (catalog.index_of_grasp(g, ()) for g in (14, 22, 24, 27, 29))
    assert counts.shape == (9, 33, 33, 33)
    assert counts[pen, g22, g29, g24] == 4 == counts.sum()
    assert strength[ball, g24, g27] == 2.0  # the parent set's override beats the object's
    assert strength[ball, g24, g14] == 7.0 and (strength[pen] == 30.0).all()
    assert successes[ball, g24, g14] == 2 == successes.sum()
    assert failures[ball, g24, g14] == 1 == failures.sum()


def test_the_revision_and_the_seeded_hyperparameters(database_url: str) -> None:
    with session_scope(database_url) as session:
        assert read_revision(session) == 0
        assert read_hyperparameters(session) == Hyperparameters.paper_defaults()
    with session_scope(database_url, write=True) as session:
        assert bump_revision(session) == 1 and bump_revision(session) == 2
    with session_scope(database_url) as session:
        assert read_revision(session) == 2
    defaults = Hyperparameters.paper_defaults()
    assert (defaults.horizon, defaults.p_easy, defaults.p_complex, defaults.p_impossible,
            defaults.prior_strength) == (5, 0.8, 0.2, 0.0, 30.0)  # II-A, III-A.1, IV
