"""Two computers, each with its own `dexlaunch up`: a module on B reads a module on A and
`dexlaunch ps` shows both. Once on loopback, once across two network namespaces with shared
memory off, so the data really crosses a link."""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import pytest

from tests.conftest import REPO, free_port
from tests.launch.helpers import PY, LauncherProc, wait_until, write_manifest
from tests.launch.netns import netns_pair, unavailable


def ps_json(ep: str, netns: str | None) -> dict:
    cmd = [PY, "-m", "dexlaunch", "ps", "--connect", ep, "--json"]
    if netns:
        cmd = ["ip", "netns", "exec", netns, *cmd]
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def run_two(tmp_path: Path, addr_a: str, addr_b: str, ns_a: str | None, ns_b: str | None,
            shm: bool) -> None:
    ep_a, ep_b = f"tcp/{addr_a}:{free_port()}", f"tcp/{addr_b}:{free_port()}"
    man = write_manifest(tmp_path / "two.yaml", "two", [
        {"name": "a", "listen": [ep_a], "shm": shm},
        {"name": "b", "listen": [ep_b], "shm": shm},
    ], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "a",
         "params": {"rate_hz": 20}},
        {"name": "listener", "entry": "tests.launch.fault_modules:Listener", "computer": "b"},
    ])
    la = LauncherProc(man, "--computer", "a", netns=ns_a, log_dir=tmp_path / "a")
    lb = LauncherProc(man, "--computer", "b", netns=ns_b, log_dir=tmp_path / "b")
    try:
        assert la.wait_line("a/tick: running", 20), la.text()
        assert lb.wait_line("b/listener: running", 20), lb.text()
        assert "listener" not in la.text() and "tick" not in lb.text()

        def both_fresh() -> dict | None:
            view = ps_json(ep_b, ns_b)
            mods = {m["module"]: m for m in view["modules"]}
            ok = ("tick" in mods and "listener" in mods and not mods["listener"]["stale_inputs"]
                  and mods["listener"]["rates"]["dex/detect/listener/lines"]["hz"] > 5)
            return view if ok else None

        view = wait_until(both_fresh, 20, step=0.2)
        assert view, (la.text(), lb.text())
        mods = {m["module"]: m for m in view["modules"]}
        assert mods["tick"]["computer"] == "a" and mods["listener"]["computer"] == "b"
        assert view["launchers"] == ["a", "b"]
        assert la.stop(signal.SIGINT) == 0 and lb.stop(signal.SIGINT) == 0
    finally:
        la.close()
        lb.close()


def test_two_computers_on_loopback(tmp_path: Path) -> None:
    run_two(tmp_path, "127.0.0.1", "127.0.0.1", None, None, shm=True)


def test_two_computers_in_two_network_namespaces(tmp_path: Path) -> None:
    why = unavailable()
    if why:
        pytest.skip(why)
    with netns_pair() as ns:
        run_two(tmp_path, ns.addr_a, ns.addr_b, ns.a, ns.b, shm=False)
