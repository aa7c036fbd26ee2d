from __future__ import annotations

import threading

from app.viewer.playback_thread import PlaybackThread
from tests.viewer.clients import PATIENCE_SECONDS, wait_for


def _thread() -> PlaybackThread:
    return PlaybackThread(threading.Lock(), frame_period=0.001)


def test_draws_the_first_frame_then_the_next_until_none_follow() -> None:
    thread = _thread()
    drawn: list[bool] = []

    def draw(advance: bool) -> bool:
        drawn.append(advance)
        return len(drawn) < 5

    thread.start(draw)
    assert thread.join(timeout=PATIENCE_SECONDS)
    assert drawn == [False, True, True, True, True]
    assert not thread.alive and not thread.playing


def test_no_frame_is_drawn_while_paused_and_resume_goes_on() -> None:
    thread = _thread()
    playing_when_drawn: list[bool] = []

    def draw(advance: bool) -> bool:
        playing_when_drawn.append(thread.playing)
        return True

    thread.start(draw)
    wait_for(lambda: len(playing_when_drawn) >= 3)
    thread.pause()
    assert thread.alive and not thread.playing
    frames_at_pause = len(playing_when_drawn)
    thread.resume()
    wait_for(lambda: len(playing_when_drawn) >= frames_at_pause + 3)
    thread.stop()
    assert not thread.alive
    assert all(playing_when_drawn), "a frame was drawn while paused"


def test_stop_wakes_a_paused_thread() -> None:
    thread = _thread()
    thread.start(lambda advance: True)
    thread.pause()
    thread.stop()
    assert not thread.alive and thread.join(timeout=0)


def test_a_frame_may_stop_its_own_thread() -> None:
    thread = _thread()
    drawn: list[bool] = []

    def draw(advance: bool) -> bool:
        drawn.append(advance)
        if advance:
            thread.stop()
        return True

    thread.start(draw)
    wait_for(lambda: len(drawn) == 2)
    wait_for(lambda: not thread.alive)
    assert drawn == [False, True]
