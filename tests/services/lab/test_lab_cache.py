"""The process's model cache: reused until the stored revision moves, advanced in place by this
process's own writes once they commit, rebuilt when anything else wrote."""

from __future__ import annotations

import pytest

import app.services.lab.cache as lab_cache_module
from app.db.engine import session_scope
from app.db.repository import bump_revision
from app.model.learning import Observation
from app.services.lab.cache import LabCache
from app.services.recording import demonstrations


def _record(database_url: str, cache: LabCache, sequence: list[int]) -> None:
    with session_scope(database_url, write=True) as session:
        demonstrations.record(session=session, cache=cache,
                              recording=demonstrations.Recording("ball", sequence, "S1"))


@pytest.fixture
def loads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The revisions of the snapshots the cache built from the database."""
    built: list[int] = []
    load = lab_cache_module.load_snapshot

    def counting(session):  # type: ignore[no-untyped-def]
        snapshot = load(session)
        built.append(snapshot.revision)
        return snapshot

    monkeypatch.setattr(lab_cache_module, "load_snapshot", counting)
    return built


def test_the_snapshot_is_reused_until_another_writer_moves_the_revision(
    database_url: str, loads: list[int]
) -> None:
    cache = LabCache(database_url)
    first = cache.current()
    assert cache.current() is first and loads == [0]
    with session_scope(database_url, write=True) as session:
        bump_revision(session)  # a write this cache did not see
    assert cache.current().revision == 1 and loads == [0, 1]


def test_a_write_of_this_process_advances_the_cache_without_a_rebuild(
    database_url: str, loads: list[int]
) -> None:
    cache = LabCache(database_url)
    before = cache.current()
    _record(database_url, cache, [24, 14, 27])
    after = cache.current()
    assert loads == [0] and after.revision == 1
    assert sum(int(p.sum()) for p in after.model.observed.values()) == 2
    assert before.model.observed == {}


def test_a_rolled_back_write_leaves_the_cache_alone(database_url: str, loads: list[int]) -> None:
    cache = LabCache(database_url)
    before = cache.current()
    with pytest.raises(RuntimeError), session_scope(database_url, write=True) as session:
        demonstrations.record(session=session, cache=cache,
                              recording=demonstrations.Recording(object_id="ball",
                              sequence=[24, 14, 27], subject="S1"))
        raise RuntimeError("the request failed after the write")
    assert cache.current() is before and loads == [0]


def test_a_cache_that_missed_a_revision_rebuilds_rather_than_advances(
    database_url: str, loads: list[int]
) -> None:
    cache = LabCache(database_url)
    before = cache.current()
    observed = [Observation(state=0, goal=2, action=2)]
    with session_scope(database_url, write=True) as session:
        bump_revision(session)  # someone else's write, in between
        revision = bump_revision(session)
        cache.advance_after_commit(session, revision, 0, observed, +1)
    assert cache.current() is not before and cache.current().model.observed == {}
    assert loads == [0, 2]  # rebuilt from the database, not advanced from revision 0
