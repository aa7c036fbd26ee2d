"""The memo of encoded read answers: keyed with their revision, bounded in bytes, LRU."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from app.services.lab.answer_memo import AnswerMemo


def test_an_answer_is_found_only_under_its_own_key() -> None:
    memo = AnswerMemo()
    memo.put((3, "plan", 24, 27), b"at revision 3")
    assert memo.get((3, "plan", 24, 27)) == b"at revision 3"
    assert memo.get((4, "plan", 24, 27)) is None  # the next revision computes anew


def test_the_least_recently_used_answers_go_first() -> None:
    memo = AnswerMemo(capacity_bytes=10)
    memo.put((1,), b"aaaa")
    memo.put((2,), b"bbbb")
    assert memo.get((1,)) == b"aaaa"  # now the most recent
    memo.put((3,), b"cccc")  # 12 bytes: (2,) goes
    assert memo.get((2,)) is None and memo.get((1,)) == b"aaaa" and memo.get((3,)) == b"cccc"


def test_an_answer_larger_than_the_capacity_is_not_kept() -> None:
    memo = AnswerMemo(capacity_bytes=4)
    memo.put((1,), b"12345")
    assert memo.get((1,)) is None and len(memo) == 0


@given(st.lists(st.tuples(st.integers(0, 8), st.binary(min_size=1, max_size=12)),
                min_size=1, max_size=60))
def test_the_memo_keeps_newest_answers_within_its_bound(puts: list[tuple[int, bytes]]) -> None:
    """What it holds is each key's last answer, the most recent keys (never an older one in
    place of a newer), the last put among them, and at most the capacity in bytes."""
    memo = AnswerMemo(capacity_bytes=30)
    for key, answer in puts:
        memo.put((key,), answer)
    newest: dict[int, bytes] = {}
    for key, answer in reversed(puts):
        newest.setdefault(key, answer)  # newest first
    kept = [key for key in newest if memo.get((key,)) is not None]
    assert kept == list(newest)[:len(kept)]
    assert kept[0] == puts[-1][0]
    assert all(memo.get((key,)) == newest[key] for key in kept)
    assert sum(len(newest[key]) for key in kept) <= 30
