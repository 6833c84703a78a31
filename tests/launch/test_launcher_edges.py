"""The launcher under faults of its own surroundings: a slow or closed stdout, a stall of
the launcher itself, SIGHUP, modules that leave children behind, very long output lines, a
module that fails in setup, a second Ctrl-C, unusable options."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli import assert_refused, dexlaunch
from tests.conftest import REPO, free_port, wait_until
from tests.launch.helpers import LauncherProc, running, session_processes, write_manifest

DEMO = [{"name": "vehicle", "entry": "dexlaunch.demo:DemoVehicle", "computer": "pc",
         "params": {"rate_hz": 10}}]


def manifest(tmp: Path, modules: list[dict], **extra) -> Path:
    return write_manifest(tmp / "m.yaml", "edges", [{"name": "pc", "listen": [
        f"tcp/127.0.0.1:{free_port()}"]}], [*DEMO, *modules], **extra)


def children_of(text: str) -> list[int]:
    return [int(p) for m in re.finditer(r"children (\d+) (\d+)", text) for p in m.groups()]


def test_a_closed_stdout_neither_hangs_the_launcher_nor_leaves_modules(tmp_path: Path) -> None:
    # `dexlaunch up ... | head -2`: the launcher's next write raised BrokenPipeError out of its
    # loop, and it hung for ever with its modules running unsupervised.
    man = manifest(tmp_path, [{"name": "v2", "entry": "dexlaunch.demo:DemoVehicle",
                               "computer": "pc"}])
    p = subprocess.Popen([sys.executable, "-m", "dexlaunch", "up", str(man), "--plain",
                          "--duration", "3", "--log-dir", str(tmp_path / "logs")], cwd=REPO,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert p.stdout is not None
        p.stdout.readline()
        p.stdout.close()  # what head does after its lines
        assert p.wait(timeout=30) == 0
        assert b"Traceback" not in p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)


def test_a_slow_reader_does_not_stall_supervision(tmp_path: Path) -> None:
    # A chatty module and a stdout nobody reads for a while: every write blocked the loop, the
    # watchdogs stopped, and when the reader came back the launcher killed healthy modules.
    man = manifest(tmp_path, [{"name": "chatty", "entry": "tests.launch.fault_modules:LongLines",
                               "computer": "pc", "params": {"length": 2000, "every_s": 0.002}}],
                   defaults={"watchdog_s": 2.0})
    p = subprocess.Popen([sys.executable, "-m", "dexlaunch", "up", str(man), "--plain",
                          "--duration", "8", "--log-dir", str(tmp_path / "logs")], cwd=REPO,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        time.sleep(6)  # the pipe (64 KB) is full after a few lines; nobody reads
        out, _ = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
    text = out.decode(errors="replace")
    assert p.returncode == 0, text[-2000:]
    assert "watchdog" not in text and "stopped; no failures" in text
    assert (tmp_path / "logs" / "chatty.log").stat().st_size > 1_000_000  # the log has it all


def test_a_stalled_launcher_does_not_blame_its_modules(tmp_path: Path) -> None:
    man = manifest(tmp_path, [], defaults={"watchdog_s": 1.5})
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"vehicle: running", 30)
        la.proc.send_signal(signal.SIGSTOP)
        time.sleep(3.0)  # twice the watchdog
        la.proc.send_signal(signal.SIGCONT)
        assert la.wait_line(r"the launcher was stalled for", 10), la.text()
        time.sleep(2.0)
        assert la.stop() == 0, la.text()
        assert "watchdog" not in la.text().replace("module watchdogs start again", "")
    finally:
        la.close()


def test_sighup_stops_the_session_and_no_child_of_a_module_is_left(tmp_path: Path) -> None:
    man = manifest(tmp_path, [{"name": "parent", "entry": "tests.launch.fault_modules:WithChildren",
                               "computer": "pc"}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"parent \| children \d+ \d+", 30), la.text()
        kids = children_of(la.text())
        assert all(running(k) for k in kids)
        assert la.stop(signal.SIGHUP) == 0, la.text()
        assert "stopping" in la.text()
        assert not [k for k in kids if running(k)], la.text()
        assert not session_processes(la.mark)
    finally:
        la.close()


def test_a_module_that_exits_leaves_no_children_behind(tmp_path: Path) -> None:
    man = manifest(tmp_path, [{"name": "parent", "entry": "tests.launch.fault_modules:WithChildren",
                               "computer": "pc", "params": {"exit_after_s": 0.5},
                               "restart": {"policy": "never"}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"parent: exited with code 0", 30), la.text()
        kids = children_of(la.text())
        assert len(kids) == 2
        # The one in its own module's group goes with the module; the one that left the group
        # (a session of its own) is the launcher's, as the subreaper, and goes at shutdown.
        assert wait_until(lambda: not running(kids[0]), 5)
        assert la.stop() == 0, la.text()
        assert not running(kids[1]), la.text()
    finally:
        la.close()


def test_a_line_longer_than_the_pump_limit_is_logged_in_pieces(tmp_path: Path) -> None:
    # With exec'd modules (--no-zygote) a line over 64 KB raised ValueError in the output pump,
    # with a traceback, and the module's later output was lost.
    man = manifest(tmp_path, [{"name": "long", "entry": "tests.launch.fault_modules:LongLines",
                               "computer": "pc", "params": {"length": 200_000}}])
    la = LauncherProc(man, "--no-zygote", log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"long \| after 5$", 60), la.text()[-2000:]
        assert la.stop() == 0
    finally:
        la.close()
    log = (tmp_path / "logs" / "long.log").read_text()
    assert "before\n" in log and "after 5\n" in log
    assert log.count("x") == 200_000
    assert "Traceback" not in la.text() and "Separator is not found" not in la.text()


def test_a_module_that_fails_in_setup_is_never_reported_running(tmp_path: Path) -> None:
    # Its last status (STOPPED, from Module.run's finally) was taken for a first heartbeat.
    man = manifest(tmp_path, [{"name": "boom", "entry": "tests.launch.fault_modules:FailingSetup",
                               "computer": "pc", "restart": {"max_restarts": 0}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"boom: exited with code 1", 30), la.text()
        assert "boom: running" not in la.text()
        assert la.stop() == 1
    finally:
        la.close()


def test_a_second_ctrl_c_names_what_it_killed_and_fails(tmp_path: Path) -> None:
    # Its event loop blocks once it runs, so SIGTERM cannot stop it; no watchdog kills it.
    man = manifest(tmp_path, [{"name": "stubborn", "entry": "tests.launch.fault_modules:Hanger",
                               "computer": "pc", "params": {"after_s": 0.3}, "watchdog_s": 0}],
                   grace_s=20)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"stubborn: running", 30), la.text()
        time.sleep(1.0)  # its loop is blocked from 0.3 s on
        la.proc.send_signal(signal.SIGINT)
        assert la.wait_line(r"stopping 2 modules", 10)
        la.proc.send_signal(signal.SIGINT)
        assert la.stop(timeout=20) == 1, la.text()
        assert re.search(r"killed at once \(a second stop request\)", la.text()), la.text()
    finally:
        la.close()


def test_unusable_options_are_refused_before_anything_starts(tmp_path: Path) -> None:
    man = manifest(tmp_path, [])
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert_refused(dexlaunch("up", man, "--log-dir", a_file / "logs"), "--log-dir")
    for bad in ("0", "-1", "nan", "inf"):
        assert_refused(dexlaunch("up", man, "--duration", bad), "--duration")
    assert_refused(dexlaunch("up", man, "--only", ","), "names no module")


@pytest.mark.parametrize("entry", ["ThreadDies", "TaskDies"])
def test_a_module_whose_device_thread_dies_ends_so_the_launcher_restarts_it(tmp_path: Path,
                                                                           entry: str) -> None:
    # Before, the module lived on with its status and no data (a SICK node whose driver thread
    # died on an unplug; a simulated controller whose run task raised), and exited 0 at the
    # end, so on-failure never restarted it.
    man = manifest(tmp_path, [{"name": "dev", "entry": f"tests.launch.fault_modules:{entry}",
                               "computer": "pc", "params": {"after_s": 0.5},
                               "restart": {"max_restarts": 1, "backoff_s": 0.1}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"dev: exited with code 1; restart in", 30), la.text()
        assert len(la.started().get("dev", [])) >= 1
        assert la.wait_line(r"dev: exited with code 1; gave up", 30), la.text()
        assert la.stop() == 1
    finally:
        la.close()


def test_sigint_to_the_whole_session_gives_no_traceback(tmp_path: Path) -> None:
    # `pkill -INT -f 'dexlaunch up ...'` reaches the zygote too (forks keep the launcher's
    # command line): it printed a KeyboardInterrupt traceback.
    man = manifest(tmp_path, [])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"vehicle: running", 30)
        for pid in session_processes(la.mark):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGINT)
        la.stop(timeout=20)
        assert "Traceback" not in la.text() and "KeyboardInterrupt" not in la.text(), la.text()
    finally:
        la.close()


def test_bad_module_and_ps_options_are_usage_errors() -> None:
    r = subprocess.run([sys.executable, "-m", "topics.runtime", "dexlaunch.demo:DemoVehicle",
                        "--timeout", "dex/vehicle/state=fast"], cwd=REPO, capture_output=True,
                       text=True, timeout=60)
    assert_refused(r, "'fast' is not a number of seconds")
    assert_refused(dexlaunch("ps", "--connect", "garbage"), "not of the form tcp/HOST:PORT")


def test_topics_with_no_session_fails() -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    r = dexlaunch("topics", "--connect", ep, "--duration", "1")
    assert_refused(r, f"no messages in 1 s on {ep}", code=1)


def test_a_module_that_stood_still_less_than_its_watchdog_is_not_killed(tmp_path: Path) -> None:
    # Its router link expires after a 1 s pause; the reconnect delays its next heartbeat by
    # more than 1 s, and a 3 s watchdog killed a module paused 2-2.5 s. Longer than the
    # watchdog is still a hang.
    man = manifest(tmp_path, [], defaults={"watchdog_s": 3.0})
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    pid = 0
    try:
        assert la.wait_line(r"vehicle: running", 30)
        pid = la.started()["vehicle"][0]
        time.sleep(1.2)
        os.kill(pid, signal.SIGSTOP)
        time.sleep(2.3)
        os.kill(pid, signal.SIGCONT)
        time.sleep(3.5)
        assert "watchdog" not in la.text(), la.text()
        os.kill(pid, signal.SIGSTOP)  # now longer than the watchdog
        assert la.wait_line(r"vehicle: watchdog: no heartbeat", 10), la.text()
        assert wait_until(lambda: len(la.started()["vehicle"]) == 2, 10), la.text()  # restarted
    finally:
        if pid:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
        la.close()
