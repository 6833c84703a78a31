"""`dexlaunch attach`: the attached copy takes the slot, never alongside the owner's copy,
and the owner's copy comes back when it ends."""

from __future__ import annotations

import signal
import subprocess
import threading
import time
from pathlib import Path

import psutil

from dexlaunch.attach import Attach, AttachError
from dexlaunch.client import open_client
from dexlaunch.manifest import load_manifest
from tests.conftest import REPO, free_port
from tests.launch.helpers import PY, LauncherProc, running, wait_until, write_manifest
from topics.bus import Bus, BusConfig
from topics.runtime import alive_key


def ticker_manifest(tmp_path: Path, session: str, **params: object) -> tuple[Path, str]:
    """A session of one Ticker module `tick` on computer `pc`, and its router endpoint."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / f"{session}.yaml", session, [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         **({"params": params} if params else {})}])
    return man, ep


def test_attach_takes_over_the_slot_and_hands_it_back(tmp_path: Path) -> None:
    man, ep = ticker_manifest(tmp_path, "att", rate_hz=20, offset=1.0)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    bus = Bus(BusConfig(connect=[ep]))
    events: list[str] = []
    lock = threading.Lock()

    def on_alive(sample) -> None:
        with lock:
            events.append(str(sample.kind))

    bus.session.liveliness().declare_subscriber(alive_key("pc", "tick"), on_alive, history=True)
    lines = bus.latest("dex/detect/ticker/lines", timeout=0.5)
    att = None
    try:
        assert la.wait_line("pc/tick: running", 20), la.text()
        own = la.started()["tick"][0]
        assert wait_until(lambda: (m := lines.get()) and m.fits[0].c == 1.0, 10)
        att = subprocess.Popen([PY, "-m", "dexlaunch", "attach", str(man), "tick",
                                "--param", "offset=100"], cwd=REPO, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        assert wait_until(lambda: (m := lines.get()) and m.fits[0].c == 100.0, 20), la.text()
        assert not running(own)
        children = psutil.Process(att.pid).children()
        assert len(children) == 1
        time.sleep(0.5)
        assert la.started()["tick"] == [own], "the launcher restarted its copy while attached"
        # A second attach is refused while this one holds the slot (it used to wait, then
        # start beside the launcher's own copy once the first one's module went).
        second = subprocess.run([PY, "-m", "dexlaunch", "attach", str(man), "tick"], cwd=REPO,
                                capture_output=True, text=True, timeout=60)
        assert second.returncode != 0 and "attached already" in second.stderr, second.stderr
        assert "Traceback" not in second.stderr

        att.send_signal(signal.SIGINT)  # Ctrl-C in the attached terminal
        assert att.wait(timeout=15) == 0
        assert wait_until(lambda: (m := lines.get()) and m.fits[0].c == 1.0, 20), la.text()
        assert len(la.started()["tick"]) == 2
        with lock:
            kinds = ["PUT" if "PUT" in k else "DELETE" for k in events]
        # Owner, attached, owner again, and never two tokens at once.
        assert kinds[:5] == ["PUT", "DELETE", "PUT", "DELETE", "PUT"], kinds
        assert la.stop(signal.SIGINT) == 0, la.text()
    finally:
        if att is not None and att.poll() is None:
            att.kill()
            att.wait(timeout=5)
        bus.close()
        la.close()


def test_user_errors_of_attach_and_ps_are_plain(tmp_path: Path) -> None:
    man, _ep = ticker_manifest(tmp_path, "none")

    def start(*args: str) -> subprocess.Popen[str]:
        return subprocess.Popen([PY, "-m", "dexlaunch", *args], cwd=REPO, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def done(proc: subprocess.Popen[str]) -> subprocess.CompletedProcess[str]:
        out, err = proc.communicate(timeout=30)
        return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)

    # All three at once: each is a fresh interpreter, and `ps` waits for a connect timeout.
    procs = [start("attach", str(man), "tick", "--param", "rate_hz=fast"),
             start("attach", str(man), "nobody"),
             start("ps", str(man))]  # no launcher is running
    bad, unknown, alone = (done(p) for p in procs)
    assert bad.returncode == 2 and "parameter rate_hz" in bad.stderr and "'fast'" in bad.stderr
    assert unknown.returncode == 2 and "no module 'nobody'" in unknown.stderr
    assert alone.returncode == 1 and "no launcher reachable" in alone.stderr
    for out in (bad, unknown, alone):
        assert "Traceback" not in out.stderr


def test_attach_of_a_module_killed_by_a_signal_exits_128_plus_the_signal(tmp_path: Path) -> None:
    man, _ep = ticker_manifest(tmp_path, "att9", rate_hz=20, offset=1.0)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    att = None
    try:
        assert la.wait_line("pc/tick: running", 20), la.text()
        att = subprocess.Popen([PY, "-m", "dexlaunch", "attach", str(man), "tick"], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert wait_until(lambda: len(psutil.Process(att.pid).children()) == 1, 20)
        psutil.Process(att.pid).children()[0].kill()
        _out, err = att.communicate(timeout=20)
        assert att.returncode == 128 + signal.SIGKILL, err  # was 247 (sys.exit(-9))
        assert "killed by signal 9" in err
        assert la.wait_line("pc/tick: started pid", 20, after=0.0)
        assert la.stop(signal.SIGINT) == 0, la.text()
    finally:
        if att is not None and att.poll() is None:
            att.kill()
            att.wait(timeout=5)
        la.close()


def test_two_attaches_at_the_same_moment_take_the_slot_once(tmp_path: Path) -> None:
    # Both used to pass the "attached already" check when they made it at the same moment
    # (two terminals, a script), and both started their copy of the module.
    man, ep = ticker_manifest(tmp_path, "att2", rate_hz=20)
    spec = next(m for m in load_manifest(man).all_modules() if m.name == "tick")
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    buses: list[Bus] = []
    try:
        assert la.wait_line("pc/tick: running", 20), la.text()
        buses = [open_client([ep]) for _ in range(2)]
        atts = [Attach(spec, {}, [ep], holder=h) for h in ("host-a:1", "host-b:2")]
        together = threading.Barrier(2, timeout=10)
        outcome: dict[int, str] = {}

        def take(i: int) -> None:
            together.wait()
            try:
                atts[i].take_slot(buses[i])
                outcome[i] = "holds"
            except AttachError as exc:
                outcome[i] = str(exc)

        threads = [threading.Thread(target=take, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=30)
        assert sorted(outcome) == [0, 1], outcome
        assert list(outcome.values()).count("holds") == 1, outcome
        assert any("attached already" in o for o in outcome.values()), outcome
        winner = next(i for i, o in outcome.items() if o == "holds")
        time.sleep(1.0)
        assert len(la.started()["tick"]) == 1, "the launcher restarted its copy while attached"
        atts[winner].release()
        assert wait_until(lambda: len(la.started()["tick"]) == 2, 20), la.text()  # handed back
        assert la.stop(signal.SIGINT) == 0, la.text()
    finally:
        for b in buses:
            b.close()
        la.close()
