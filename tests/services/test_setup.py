"""services/setup.py's reseed (`inhand db reseed`): a lab seeded with older facts adopts the
shipped ones and keeps its records; `inhand serve` says when the two differ. The CLI's test is
here beside the older lab it needs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from sqlalchemy import func, select

from app.cli.serve import _seed_notice
from app.db.engine import session_scope
from app.db.tables import (
    ApiTokenRow,
    CountRow,
    DemonstrationRow,
    HyperparametersRow,
    ObjectRow,
    TransitionOverrideRow,
    WriteLogRow,
)
from app.errors import Conflict
from app.seed import SEED_DIR, load_seed
from app.services import transitions
from app.services.auth import create_token
from app.services.lab import hyperparameters
from app.services.lab.cache import lab_cache
from app.services.recording import demonstrations
from app.services.setup import fact_differences, prepare_database, reseed
from tests.cli.runner import run


def _older_seed(tmp_path: Path) -> Path:
    """A copy of the shipped seed as an older release might have had it: prismatic grasps on
    the ball, a wrap on the bottle's neck, another aperture and posture for grasp 24, an
    override since dropped."""
    copy = tmp_path / "old_seed"
    shutil.copytree(SEED_DIR, copy)
    objects = copy / "objects.toml"
    text = objects.read_text()
    old_lists = [
        ("grasps = [9, 11, 13, 14, 26, 27, 28]", "grasps = [6, 7, 8, 9, 11, 13, 14, 26, 27, 28]"),
        ("grasps = [2, 7, 8, 9, 14, 27, 31]", "grasps = [1, 2, 7, 8, 9, 14, 27, 31]"),
    ]
    for new, old in old_lists:
        assert text.count(new) == 1
        text = text.replace(new, old)
    objects.write_text(text)
    grasps = copy / "grasps.csv"
    line = "24,Tip Pinch,precision,pad,abducted,2,cylinder,1-12,no,tips,yes"
    assert line in grasps.read_text()
    older = line.replace("1-12,no,tips", "1-10,no,pads")
    grasps.write_text(grasps.read_text().replace(line, older))
    with (copy / "transition_overrides.csv").open("a") as overrides:
        overrides.write("1,2,complex,an override an older seed shipped\n")
    (copy / "transition_classes.csv").unlink()  # derived, never read
    return copy


@pytest.fixture
def old_lab(tmp_path: Path) -> str:
    """A lab seeded from the older facts, with demonstrations, an admin's overrides, settings
    and a token."""
    url = f"sqlite:///{tmp_path / 'old.db'}"
    prepare_database(url, _older_seed(tmp_path))
    cache = lab_cache(url)
    with session_scope(url, write=True) as session:
        demonstrations.record(session=session, cache=cache,
                              recording=demonstrations.Recording(object_id="ball",
                              sequence=[6, 13, 27], subject="S1"))
    with session_scope(url, write=True) as session:
        transitions.set_override(session=session, cache=cache, from_grasp=2, to_grasp=1,
                                 transition_class="impossible", reason="an admin's")
        transitions.set_override(session=session, cache=cache, from_grasp=24, to_grasp=14,
                                 transition_class="complex", object_id="ball", reason="slips")
        hyperparameters.update(session=session, p_complex=0.3)
        create_token(session, name="station-1", role="operator")
    return url


def _records(url: str) -> dict[str, object]:
    """What a reseed must keep."""
    with session_scope(url, snapshot=True) as session:
        return {
            "demonstrations": session.scalars(select(DemonstrationRow.sequence)).all(),
            "counts": sorted(tuple(r) for r in session.execute(
                select(CountRow.object_id, CountRow.state, CountRow.goal, CountRow.action,
                       CountRow.count))),
            "tokens": session.scalars(select(ApiTokenRow.name)).all(),
            "p_complex": session.scalar(select(HyperparametersRow.p_complex)),
            "admin overrides": sorted(tuple(r) for r in session.execute(
                select(TransitionOverrideRow.scope, TransitionOverrideRow.from_grasp,
                       TransitionOverrideRow.to_grasp, TransitionOverrideRow.transition_class)
                .where(TransitionOverrideRow.reason.in_(["an admin's", "slips"])))),
        }


def _revision(url: str) -> int:
    with session_scope(url, snapshot=True) as session:
        return int(session.scalar(select(HyperparametersRow.revision)))


def test_an_older_lab_differs_from_the_shipped_facts(old_lab: str) -> None:
    with session_scope(old_lab, snapshot=True) as session:
        differing = fact_differences(session, load_seed())
    assert differing == ["grasps", "infeasible_grasps", "object_parts", "transition_classes",
                         "transition_overrides"]


def test_reseed_adopts_the_facts_and_keeps_the_records(old_lab: str) -> None:
    before, revision = _records(old_lab), _revision(old_lab)
    with session_scope(old_lab, write=True) as session:
        result = reseed(session, load_seed())
    assert result.changed == ["grasps", "infeasible_grasps", "object_parts",
                              "transition_classes", "transition_overrides"]
    assert result.revision == revision + 1 == _revision(old_lab)
    assert result.kept_overrides == 1  # the admin's 2 -> 1 for every object
    assert _records(old_lab) == before
    with session_scope(old_lab, snapshot=True) as session:
        assert fact_differences(session, load_seed()) == []
        seeded = {(r.from_grasp, r.to_grasp, r.reason) for r in session.scalars(
            select(TransitionOverrideRow).where(TransitionOverrideRow.scope == "*"))}
        assert session.scalar(select(func.count()).where(WriteLogRow.action == "db.reseed")) == 1
    assert (1, 2, "an override an older seed shipped") not in seeded
    assert {(o.source, o.target, o.reason) for o in load_seed().overrides} <= seeded
    snapshot = lab_cache(old_lab).current()  # a cache of the old revision rebuilds
    ball = next(o for o in snapshot.catalog.objects if o.id == "ball")
    assert {6, 7, 8} <= ball.infeasible_grasps
    assert snapshot.classes.rule_names[snapshot.classes.rule[2, 0, 11]] == "parts_apart"


def test_reseeding_the_shipped_facts_changes_nothing(database_url: str) -> None:
    revision = _revision(database_url)
    with session_scope(database_url, write=True) as session:
        result = reseed(session, load_seed())
    assert result.changed == [] and _revision(database_url) == revision


def test_reseed_refuses_a_lab_with_an_object_the_seed_lacks(old_lab: str) -> None:
    with session_scope(old_lab, write=True) as session:
        session.add(ObjectRow(id="spoon", position=99, name="Spoon", shape="rounded",
                              size="long", rationale=""))
    with pytest.raises(Conflict, match="spoon"), session_scope(old_lab, write=True) as session:
        reseed(session, load_seed())
    with session_scope(old_lab, snapshot=True) as session:
        assert "object_parts" in fact_differences(session, load_seed())


def test_the_cli_reseeds_and_serve_names_what_differs(old_lab: str) -> None:
    notice = _seed_notice(old_lab)
    assert "grasps, infeasible_grasps, object_parts" in notice and "inhand db reseed" in notice
    result = run("db", "reseed", database_url=old_lab)
    assert result.exit_code == 0, result.output
    assert "replaced grasps, infeasible_grasps" in result.output
    assert _seed_notice(old_lab) == ""
    again = run("db", "reseed", database_url=old_lab)
    assert "already has the facts" in again.output
