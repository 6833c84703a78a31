"""Damaged copies of a real RNDF never crash the parser: a result or an RndfError, each error
pointing at a real line of the file."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from modules.roadnet import RndfError, parse_rndf
from tests.conftest import DATA

LINES = (DATA / "rndf" / "swri_site_visit_with_zones.rndf").read_text().splitlines()
TOKENS = ["lane", "end_lane", "segment", "zone", "exit", "1.1.1", "9.9.9", "x", "/*", "*/", "12", "-98.6"]


def _check(lines: list[str]) -> None:
    try:
        parse_rndf("\n".join(lines), "fuzz.rndf")
    except RndfError as exc:
        assert exc.errors
        for e in exc.errors:
            assert 0 < e.line <= max(len(lines), 1) and e.path == "fuzz.rndf" and e.reason


@settings(max_examples=150, deadline=None)
@given(st.integers(0, len(LINES) - 1), st.integers(1, 5))
def test_deleting_lines(start: int, count: int) -> None:
    _check(LINES[:start] + LINES[start + count:])


@settings(max_examples=150, deadline=None)
@given(st.integers(0, len(LINES)), st.lists(st.sampled_from(TOKENS), min_size=1, max_size=4))
def test_inserting_a_garbage_line(at: int, words: list[str]) -> None:
    _check(LINES[:at] + [" ".join(words)] + LINES[at:])
