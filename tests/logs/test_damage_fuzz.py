"""Any truncation or byte damage of a log is read up to the damage, never raised."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from logs.info import log_info
from logs.reader import LogOpenError, LogReader
from logs.recover import recover
from tests.logs.conftest import synthetic_log

GOOD: dict[str, bytes] = {}  # outside the fixture's value, so hypothesis does not print it


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz")
    for comp in ("zstd", "lz4"):
        GOOD[comp] = synthetic_log(d / f"good-{comp}.mcap", seconds=2, hz=50, chunk_bytes=2048,
                                   compression=comp).read_bytes()
    return d


@settings(max_examples=60, deadline=None)
@given(comp=st.sampled_from(["zstd", "lz4"]), cut=st.floats(0.0, 1.0),
       flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), max_size=4))
def test_damaged_file_never_raises(work: Path, comp: str, cut: float,
                                   flips: list[tuple[float, int]]) -> None:
    d = work
    data = bytearray(GOOD[comp])
    for where, x in flips:
        data[int(where * (len(data) - 1))] ^= x
    if cut < 0.99:
        data = data[: int(cut * len(data))]
    path = d / "bad.mcap"
    path.write_bytes(bytes(data))
    try:
        with LogReader(str(path)) as r:
            times = [m.log_time for m in r.messages()]
            assert times == sorted(times)
            mid = r.start_time + (r.end_time - r.start_time) // 2
            assert all(m.log_time >= mid for m in r.messages(start=mid))
        log_info(str(path))
        recover(str(path), str(d / "recovered.mcap"))
    except LogOpenError as exc:
        assert "bad.mcap" in str(exc)
