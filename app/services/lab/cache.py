"""The lab's model as of the last committed write, cached per process and advanced in place.

Advanced in place of a rebuild when this process itself records a demonstration or a robot execution
(the robot's model is then built again on first use, once per revision).

Every write that changes the model bumps the stored revision in its own transaction
(`db.repository.bump_revision`). A request compares the stored revision (read on a held
connection, `db.revision_probe`: microseconds) with the cached one; a difference it did not
make itself (another worker, another host, an override) triggers a full rebuild.

Read routes memoise their encoded answers per (revision, query) in `answers`: an answer is
reused only while the model it was computed from is the newest.
"""

from __future__ import annotations

import threading
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import lru_cache

from sqlalchemy.orm import Session

from app.db.engine import get_engine, on_commit, session_scope
from app.db.revision_probe import RevisionProbe
from app.model.learning import Observation
from app.model.robot import Execution
from app.services.lab.answer_memo import AnswerMemo
from app.services.lab.state import LabSnapshot, load_snapshot


class LabCache:
    """The newest snapshot this process knows, for one database."""

    def __init__(self, database_url: str) -> None:
        self._database_url = database_url
        self._lock = threading.Lock()
        self._snapshot: LabSnapshot | None = None
        self._probe = RevisionProbe(get_engine(database_url))
        #: Encoded answers of read routes, keyed by the revision they were computed at first.
        self.answers = AnswerMemo()

    def fresh(self) -> LabSnapshot | None:
        """The cached snapshot if it is as new as the last committed revision, else None.

        Then `current` rebuilds it. Costs microseconds: run on every request, without a
        thread.
        """
        revision = self._probe.revision()
        snapshot = self._snapshot
        # Newer than the probe read: this process committed (and advanced the cache) meanwhile.
        if snapshot is not None and snapshot.revision >= revision:
            return snapshot
        return None

    def current(self) -> LabSnapshot:
        """The snapshot at the last committed revision (rebuilt if another writer moved it)."""
        snapshot = self.fresh()
        if snapshot is not None:
            return snapshot
        with session_scope(self._database_url, snapshot=True) as session:
            snapshot = load_snapshot(session)
        with self._lock:
            if self._snapshot is None or self._snapshot.revision <= snapshot.revision:
                self._snapshot = snapshot
            return self._snapshot

    def as_of(self, revision: int) -> LabSnapshot:
        """The snapshot at `revision`, for a writer whose transaction bumped it to `revision + 1`.

        Nothing else can commit a change to the model before that transaction ends: the cached
        snapshot when it is at `revision`, without reading the stored one; else `current()`.
        """
        snapshot = self._snapshot
        if snapshot is not None and snapshot.revision == revision:
            return snapshot
        return self.current()

    def _advance_after_commit(
        self, session: Session, revision: int, advance: Callable[[LabSnapshot], LabSnapshot]
    ) -> None:
        """Once `session` commits `revision`, replace the cached snapshot by `advance(snapshot)`.

        Only if the cache is exactly one revision behind (else the next read rebuilds).
        """

        def apply() -> None:
            with self._lock:
                snapshot = self._snapshot
                if snapshot is None or snapshot.revision != revision - 1:
                    return
                self._snapshot = replace(advance(snapshot), revision=revision)

        on_commit(session, apply)

    def advance_after_commit(
        self, session: Session, revision: int, object_index: int,
        observed: Sequence[Observation], delta: int,
    ) -> None:
        """Once `session` commits revision `revision`, apply its observations to the cache."""
        self.advance_all_after_commit(session, revision, [(object_index, observed)], delta)

    def advance_all_after_commit(
        self, session: Session, revision: int,
        demonstrations: Sequence[tuple[int, Sequence[Observation]]], delta: int,
    ) -> None:
        """Once `session` commits `revision`, apply each demonstration's observations to the cache.

        Each (object index, observations) demonstration: each touched (object, goal) slice is
        recomputed once, however many demonstrations touched it, all in one pass.
        """
        by_object: defaultdict[int, list[Observation]] = defaultdict(list)
        for object_index, observed in demonstrations:
            by_object[object_index].extend(observed)

        def advance(snapshot: LabSnapshot) -> LabSnapshot:
            return replace(snapshot, model=snapshot.model.with_demonstrations(by_object, delta))

        self._advance_after_commit(session, revision, advance)

    def advance_robot_after_commit(
        self, session: Session, revision: int, execution: Execution
    ) -> None:
        """Once `session` commits revision `revision`, add its execution to the cache."""
        self._advance_after_commit(session, revision, lambda snapshot: replace(
            snapshot, robot=snapshot.robot.with_execution(execution)))

    def clear(self) -> None:
        """Forget the snapshot and the answers (tests, or after restoring a database)."""
        with self._lock:
            self._snapshot = None
        self.answers.clear()
        self._probe.close()


@lru_cache(maxsize=8)
def lab_cache(database_url: str) -> LabCache:
    """The process's cache for a database URL."""
    return LabCache(database_url)
