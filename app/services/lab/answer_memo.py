"""Encoded answers of read queries, reused while the model they came from is the newest.

A robot asks the same (start, goal, object) again and again between demonstrations; its answer
is a pure function of the model revision and the query, so the bytes sent the first time can be
sent again. Every key starts with the revision the answer was computed at: a write moves the
revision, and the old answers are never looked up again (they age out, least recently used
first, within a bound on the bytes held).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Hashable

#: Bytes of answers one process keeps per database (the seed lab's plans are ~1 KB each).
DEFAULT_CAPACITY_BYTES = 32 * 1024 * 1024


class AnswerMemo:
    """A bounded, thread-safe LRU map from (revision, path, query...) to encoded answers."""

    def __init__(self, capacity_bytes: int = DEFAULT_CAPACITY_BYTES) -> None:
        self._capacity = capacity_bytes
        self._held = 0
        self._answers: OrderedDict[tuple[Hashable, ...], bytes] = OrderedDict()
        self._paths: set[Hashable] = set()  # the second element of every key ever put
        self._lock = threading.Lock()

    def holds_path(self, path: Hashable) -> bool:
        """Whether answers were ever put under keys (revision, path, ...).

        A cheap test that lets requests of other paths pass without a revision check.
        """
        return path in self._paths

    def get(self, key: tuple[Hashable, ...]) -> bytes | None:
        """The answer stored under key, or None."""
        with self._lock:
            answer = self._answers.get(key)
            if answer is not None:
                self._answers.move_to_end(key)
            return answer

    def put(self, key: tuple[Hashable, ...], answer: bytes) -> None:
        """Keep answer under key, dropping the least recently used beyond the capacity.

        An answer larger than the whole capacity is not kept.
        """
        if len(answer) > self._capacity:
            return
        with self._lock:
            if len(key) > 1:
                self._paths.add(key[1])
            previous = self._answers.pop(key, None)
            self._held += len(answer) - (len(previous) if previous is not None else 0)
            self._answers[key] = answer
            while self._held > self._capacity:
                _, dropped = self._answers.popitem(last=False)
                self._held -= len(dropped)

    def clear(self) -> None:
        """Forget every answer."""
        with self._lock:
            self._answers.clear()
            self._held = 0

    def __len__(self) -> int:
        return len(self._answers)
