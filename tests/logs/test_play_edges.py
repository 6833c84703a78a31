"""Edges of `dexlaunch play`: empty files, filters and time ranges that select nothing, a loop
over a time range, bad rates, and --paused without a terminal (docs/logs.md "play")."""

from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from pathlib import Path

import pytest

from logs.mcapfile import McapLogWriter
from logs.player import Player, PlayOptions
from logs.reader import LogReader, Record
from logs.tui import fmt_time
from tests.conftest import REPO, start_thread, wait_until
from tests.logs.conftest import DEX, T0, dexlaunch, synthetic_log

LINES = "dex/detect/peer/lines"
ALONE = ("--listen", "tcp/127.0.0.1:0", "--delay", "0")  # no session needed: a peer of its own


def empty_log(path: Path) -> Path:
    """A closed, indexed file without a message (like `log recover` of an empty file)."""
    McapLogWriter(str(path)).close()
    return path


def killed_empty_log(path: Path) -> Path:
    """What a recorder killed before its first chunk leaves: the header and nothing else."""
    scratch = path.with_suffix(".open")
    w = McapLogWriter(str(scratch))
    path.write_bytes(scratch.read_bytes())  # the bytes on disk while the writer is still open
    w.close()
    scratch.unlink()
    return path


def progress_duration(stdout: str) -> str:
    """The duration of the last plain progress line (`pos / duration xR N msgs`)."""
    lines = [ln for ln in stdout.splitlines() if " / " in ln]
    assert lines, stdout
    return lines[-1].split(" / ")[1].split()[0]


def count(path: Path) -> int:
    with LogReader(str(path)) as r:
        return sum(1 for _ in r.messages())


def log_length(path: Path) -> str:
    with LogReader(str(path)) as r:
        return fmt_time((r.end_time - r.start_time) / 1e9)


# ---- 1. files with no messages ------------------------------------------------------------------
def test_a_file_without_messages_is_left_out_of_the_timeline(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=1.0, hz=50)
    empty = empty_log(tmp_path / "empty.mcap")
    killed = killed_empty_log(tmp_path / "killed.mcap")
    r = dexlaunch("play", str(good), str(empty), *ALONE, "--rate", "8", timeout=30)
    assert r.returncode == 0, r.stderr
    assert re.search(rf"warning: {re.escape(str(empty))}: no messages.*left out", r.stderr)
    assert progress_duration(r.stdout) == log_length(good)  # not from log time 0
    assert r.stdout.strip().splitlines()[-1] == f"played {count(good)} messages"
    # the killed recorder's file: left out too, and its damage still makes the exit code 1
    r = dexlaunch("play", str(killed), str(good), *ALONE, "--rate", "8", timeout=30)
    assert r.returncode == 1, r.stderr
    assert re.search(rf"warning: {re.escape(str(killed))}: no messages.*left out", r.stderr)
    assert progress_duration(r.stdout) == log_length(good)
    assert r.stdout.strip().splitlines()[-1] == f"played {count(good)} messages"
    assert "Traceback" not in r.stderr


def test_no_file_with_a_message_is_an_error(tmp_path: Path) -> None:
    empty = empty_log(tmp_path / "empty.mcap")
    killed = killed_empty_log(tmp_path / "killed.mcap")
    r = dexlaunch("play", str(empty), str(killed), *ALONE, timeout=20)
    assert r.returncode == 1 and "error: no messages in" in r.stderr, r.stderr
    assert str(empty) in r.stderr and str(killed) in r.stderr
    assert "played" not in r.stdout and "Traceback" not in r.stderr


def test_the_player_ignores_an_empty_file_for_its_timeline(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=0.2, hz=50)
    empty = empty_log(tmp_path / "empty.mcap")
    with LogReader(str(good)) as g, LogReader(str(empty)) as e:
        p = Player([e, g], lambda rec: None, None, PlayOptions())
        assert p.t0 == g.start_time and p.duration_ns == g.end_time - g.start_time
        with pytest.raises(ValueError, match="no messages"):
            Player([e], lambda rec: None, None, PlayOptions())


# ---- 2. filters and a time range that select nothing ----------------------------------------------
@pytest.mark.parametrize("extra", [[], ["--loop"]])
def test_topics_that_match_nothing_are_an_error(tmp_path: Path, extra: list[str]) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    # the bug: with --loop this spun for ever, so the timeout bounds it
    r = dexlaunch("play", str(log), "--topics", "dex/nothing", *extra, *ALONE, timeout=20)
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "dex/nothing" in r.stderr and LINES in r.stderr and "dex/tracker/context" in r.stderr
    assert "played" not in r.stdout and "Traceback" not in r.stderr


def test_a_time_range_without_the_selected_topics_is_an_error(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=10.0, hz=50)  # no context at 4.0-4.8 s
    r = dexlaunch("play", str(log), "--topics", "dex/tracker/context", "--start", "4.1",
                  "--end", "4.7", "--loop", *ALONE, timeout=20)
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "dex/tracker/context" in r.stderr and "0:04.100" in r.stderr and "0:04.700" in r.stderr
    assert "played" not in r.stdout
    # the same range with the reports in it plays
    r = dexlaunch("play", str(log), "--start", "4.1", "--end", "4.7", "--rate", "8", *ALONE,
                  timeout=20)
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == "played 30 messages"


def test_nothing_is_published_before_a_selection_or_range_error(hub, tmp_path: Path) -> None:
    bus, ep = hub
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    got: list[str] = []
    sub = bus.session.declare_subscriber("dex/**", lambda s: got.append(str(s.key_expr)))
    try:
        for args, rc in ((["--topics", "dex/nothing"], 1), (["--start", "100"], 2),
                         (["--start", "0.5", "--end", "0.2"], 2)):
            r = dexlaunch("play", str(log), *args, "--connect", ep, "--delay", "0.3", timeout=20)
            assert r.returncode == rc, r.stderr
        time.sleep(0.3)  # anything in flight would have arrived
        assert got == []  # not even dex/clock
        # the same session and subscriber do see a play that publishes
        r = dexlaunch("play", str(log), "--connect", ep, "--delay", "0.3", "--rate", "8",
                      timeout=20)
        assert r.returncode == 0, r.stderr
        assert "no subscriber" not in r.stderr, r.stderr
        assert wait_until(lambda: LINES in got and "dex/clock" in got, 5)
    finally:
        sub.undeclare()


def test_playing_to_nobody_says_so(tmp_path: Path) -> None:
    # Before, a play that no subscriber heard (the stack not running, a wrong --connect) ended
    # as "played N messages" like one that fed the stack.
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    r = dexlaunch("play", str(log), "--rate", "8", *ALONE, timeout=20)
    assert r.returncode == 0, r.stderr  # a log may be played before anyone listens
    assert re.search(r"played [1-9]\d* messages", r.stdout), r.stdout
    assert "warning: no subscriber of the played topics was reached on tcp/" in r.stderr


# ---- 3. a loop goes back to --start ---------------------------------------------------------------
def test_loop_goes_back_to_start(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=2.0, hz=50)
    got: list[Record] = []
    with LogReader(str(log)) as r:
        p = Player([r], got.append, lambda k: k == LINES,
                   PlayOptions(rate=8, loop=True, start_s=1.0, end_s=1.2))
        th, stop = start_thread(p.run)
        try:
            assert wait_until(lambda: len(got) >= 25, 10)
        finally:
            stop.set()
            th.join(5)
    times = [rec.log_time for rec in got]
    first, last = T0 + 10**9, T0 + 1_180_000_000
    assert times[:10] == [first + i * 20_000_000 for i in range(10)]
    assert times[10] == first  # the 11th message is the one at --start again, not the log's start
    assert min(times) == first and max(times) == last


def test_loop_over_nothing_ends_instead_of_spinning(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=0.2, hz=50)
    with LogReader(str(log)) as r:
        p = Player([r], lambda rec: None, lambda k: False, PlayOptions(loop=True))
        th = threading.Thread(target=p.run, args=(threading.Event(),), daemon=True)
        th.start()
        th.join(5)
        assert not th.is_alive() and p.sent == 0


# ---- 4. the rate -------------------------------------------------------------------------------
@pytest.mark.parametrize("rate", ["inf", "nan", "-inf", "0", "-1", "fast"])
def test_a_rate_that_is_not_finite_and_positive_is_a_usage_error(tmp_path: Path,
                                                                   rate: str) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=0.2, hz=50)
    r = dexlaunch("play", str(log), f"--rate={rate}", *ALONE, timeout=20)  # = lets "-inf" in
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert f"argument --rate: '{rate}'" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("rate", [float("inf"), float("nan"), 0.0, -2.0])
def test_the_player_refuses_a_bad_rate(tmp_path: Path, rate: float) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=0.2, hz=50)
    with LogReader(str(log)) as r, pytest.raises(ValueError, match="rate"):
        Player([r], lambda rec: None, None, PlayOptions(rate=rate))


def test_an_infinite_delay_is_a_usage_error(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=0.2, hz=50)
    r = dexlaunch("play", str(log), "--listen", "tcp/127.0.0.1:0", "--delay", "inf", timeout=20)
    assert r.returncode == 2 and "argument --delay: 'inf'" in r.stderr, r.stderr


# ---- 5. the time range ---------------------------------------------------------------------------
@pytest.mark.parametrize(("args", "named"), [
    (["--start", "1000"], ["--start 1000", "after the end"]),
    (["--start", "0:05", "--end", "3"], ["--start 5 --end 3", "empty time range"]),
    (["--start", "0.5", "--end", "0.5"], ["--start 0.5 --end 0.5", "empty time range"]),
])
def test_an_empty_or_out_of_log_time_range_is_a_usage_error(tmp_path: Path, args: list[str],
                                                              named: list[str]) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    r = dexlaunch("play", str(log), *args, "--loop", *ALONE, timeout=20)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "usage: dexlaunch play" in r.stderr and "Traceback" not in r.stderr
    for word in named:
        assert word in r.stderr, r.stderr
    assert f"the log is {log_length(log)} long" in r.stderr
    assert "played" not in r.stdout


def test_a_start_at_the_last_message_still_plays_it(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    with LogReader(str(log)) as r:
        last = (r.end_time - r.start_time) / 1e9
    r = dexlaunch("play", str(log), "--start", repr(last), *ALONE, timeout=20)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "played 1 messages"


# ---- 6. --paused needs a terminal -----------------------------------------------------------------
def test_paused_without_a_terminal_is_refused(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    # neither stdin nor stdout a terminal
    r = dexlaunch("play", str(log), "--paused", *ALONE, stdin=subprocess.DEVNULL, timeout=20)
    assert r.returncode == 2 and "--paused needs a terminal" in r.stderr, r.stderr
    # stdin a terminal, stdout a pipe (`dexlaunch play --paused | tee`): keys are not read then
    master, slave = os.openpty()
    try:
        r = subprocess.run([*DEX, "play", str(log), "--paused", *ALONE], cwd=REPO, stdin=slave,
                           capture_output=True, text=True, timeout=20, start_new_session=True)
    finally:
        os.close(master)
        os.close(slave)
    assert r.returncode == 2 and "--paused needs a terminal" in r.stderr, r.stderr
    assert "played" not in r.stdout and "Traceback" not in r.stderr
