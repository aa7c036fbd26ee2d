"""The thread that plays a scene's frames one frame period apart: start, pause, resume, stop.

The thread paces itself with `threading.Event.wait`, so nothing ever sleeps inside viser's event
loop. Each frame is drawn under the scene's lock, and the thread checks for a pause under that
lock too, so `pause` returns only once no frame is being drawn and none will be until resumed.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

#: Draws a frame (the first one when its argument is False, the next one when True) under the
#: lock, and returns whether there are frames after it.
DrawFrame = Callable[[bool], bool]


class PlaybackThread:
    """A worker thread that draws a frame every frame period until told to stop."""

    def __init__(self, lock: threading.Lock, *, frame_period: float,
                 name: str = "hand-scene-playback") -> None:
        self._lock = lock
        self.frame_period = frame_period
        self._name = name
        self._worker: threading.Thread | None = None
        self._stop = threading.Event()
        self._running = threading.Event()  # set while not paused

    @property
    def alive(self) -> bool:
        """Return whether the thread is running, paused or not."""
        return self._worker is not None and self._worker.is_alive()

    @property
    def playing(self) -> bool:
        """Return whether the thread is running and not paused."""
        return self.alive and self._running.is_set()

    def start(self, draw: DrawFrame) -> None:
        """Given a frame drawer, start a thread that draws the first frame, then the others."""
        self._stop.clear()
        self._running.set()
        self._worker = threading.Thread(target=self._run, args=(draw,), daemon=True,
                                        name=self._name)
        self._worker.start()

    def pause(self) -> None:
        """Pause; on return no frame is being drawn and none will be until resumed."""
        self._running.clear()
        with self._lock:
            pass

    def resume(self) -> None:
        """Resume a paused thread (nothing happens to one that has ended)."""
        self._running.set()

    def join(self, timeout: float | None = None) -> bool:
        """Wait up to timeout seconds for the thread to end; return whether it has ended."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
        return worker is None or not worker.is_alive()

    def stop(self) -> None:
        """Stop the thread and wait for it to end (unless called from the thread itself)."""
        self._stop.set()
        self._running.set()  # wake a paused worker so it can see the stop
        worker, self._worker = self._worker, None
        if worker is not None and worker is not threading.current_thread():
            worker.join()
        self._running.clear()

    def _run(self, draw: DrawFrame) -> None:
        """Draw the first frame, then one per frame period while not paused, until done."""
        with self._lock:
            if not draw(False):
                return
        while not self._stop.is_set():
            self._running.wait()
            if self._stop.wait(self.frame_period):
                return
            with self._lock:
                if self._stop.is_set():
                    return
                if not self._running.is_set():  # paused (or stepped) while waiting
                    continue
                if not draw(True):
                    return
