"""The manifest: every error with file:line and value, include/overlay, defaults, the CLI."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from dexlaunch.manifest import ManifestError, load_manifest
from tests.conftest import REPO
from tests.launch.helpers import PY

GOOD_HEAD = """session: s
computers:
  - name: pc
    listen: [tcp/127.0.0.1:7811]
"""


def problems(path: Path, **kw: bool) -> list[str]:
    with pytest.raises(ManifestError) as info:
        load_manifest(path, **kw)
    return [str(p) for p in info.value.problems]


def has(found: list[str], where: str, *words: str) -> bool:
    return any(where in p and all(w in p for w in words) for p in found)


def test_every_error_is_reported_with_its_line_and_value(tmp_path: Path) -> None:
    m = tmp_path / "m.yaml"
    m.write_text(GOOD_HEAD + """modules:
  - name: a
    entry: tests.bus.sample_modules:Ticker
    computer: pc
    params: {rate_hz: fast}
  - name: a
    entry: tests.bus.sample_modules:Ticker
    computer: elsewhere
  - name: b
    entry: no.such.module:Thing
    computer: pc
    timeouts: {dex/not/a/topic: 1.0}
  - name: c
    entry: "python -c 'import os'"
    computer: pc
    colour: blue
""")
    found = problems(m)
    assert has(found, "m.yaml:9:", "rate_hz", "'fast'")
    assert has(found, "m.yaml:10:", "duplicate module name", "m.yaml:6")
    assert has(found, "m.yaml:12:", "unknown computer", "'elsewhere'")
    assert has(found, "m.yaml:14:", "missing entry point", "no.such.module:Thing")
    assert has(found, "m.yaml:16:", "unknown topic", "dex/not/a/topic")
    assert has(found, "m.yaml:18:", "entry", "import os")
    assert has(found, "m.yaml:20:", "unknown setting", "'blue'")
    assert len(found) == 7, found


def test_yaml_syntax_and_duplicate_keys_name_the_line(tmp_path: Path) -> None:
    m = tmp_path / "m.yaml"
    m.write_text(GOOD_HEAD + "modules:\n  - name: a\n    name: b\n")
    assert has(problems(m, entries=False), "m.yaml:7:", "duplicate key 'name'", "line 6")
    m.write_text(GOOD_HEAD + "modules: [\n  {name: a\n")
    assert has(problems(m), "m.yaml:", "YAML syntax")


def test_include_overlay_changes_only_the_hal_backends(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text("""session: shared
defaults:
  restart: {policy: always, max_restarts: 7}
modules:
  - name: cam
    entry: tests.bus.sample_modules:Ticker
    computer: pc
    params: {rate_hz: 15, offset: 1.0}
  - name: det
    entry: tests.launch.fault_modules:Listener
    computer: pc
  - name: dropped
    entry: tests.bus.sample_modules:Ticker
    computer: pc
""")
    (tmp_path / "sim.yaml").write_text(GOOD_HEAD.replace("session: s\n", "") + """include: base.yaml
defaults:
  restart: {backoff_s: 0.1}
modules:
  - name: cam
    params: {offset: 2.0}
    restart: {max_restarts: 1}
  - name: dropped
    remove: true
  - name: extra
    entry: tests.bus.sample_modules:Ticker
    computer: pc
""")
    man = load_manifest(tmp_path / "sim.yaml")
    mods = {m.name: m for m in man.modules}
    assert list(mods) == ["cam", "det", "extra"]
    assert man.session == "shared"
    assert mods["cam"].entry == "tests.bus.sample_modules:Ticker"
    assert mods["cam"].params == {"rate_hz": 15, "offset": 2.0}
    assert mods["cam"].restart.max_restarts == 1 and mods["cam"].restart.policy == "always"
    assert mods["det"].restart.max_restarts == 7 and mods["det"].restart.backoff_s == 0.1

    # An error keeps the line of the file it came from.
    (tmp_path / "sim.yaml").write_text((tmp_path / "sim.yaml").read_text().replace(
        "{offset: 2.0}", "{offset: lots}"))
    found = problems(tmp_path / "sim.yaml")
    assert has(found, "sim.yaml:9:", "offset", "'lots'"), found


def test_include_errors(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text(GOOD_HEAD + "include: [a.yaml, missing.yaml]\n")
    found = problems(tmp_path / "a.yaml")
    assert has(found, "a.yaml:5:", "include cycle") and has(found, "a.yaml:5:", "no such file")


def test_recorders_become_modules(tmp_path: Path) -> None:
    m = tmp_path / "m.yaml"
    m.write_text(GOOD_HEAD + """recorders:
  - {computer: pc, topics: [dex/vehicle/**], exclude: [dex/camera/**], dir: /tmp/x}
  - {computer: nowhere}
""")
    found = problems(m, entries=False)
    assert has(found, "m.yaml:7:", "unknown computer", "'nowhere'") and len(found) == 1
    m.write_text(m.read_text().replace("  - {computer: nowhere}\n", ""))
    rec = load_manifest(m, entries=False).all_modules()[0]
    assert rec.name == "recorder_pc" and rec.entry == "logs.recorder:Recorder"
    assert rec.params["out_dir"] == "/tmp/x" and rec.params["exclude"] == ["dex/camera/**"]


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([PY, "-m", "dexlaunch", *args], cwd=REPO, capture_output=True,
                          text=True, timeout=60)


def test_check_cli(tmp_path: Path) -> None:
    good = run_cli("check", "manifests/demo.yaml")
    assert good.returncode == 0 and "3 modules" in good.stdout, good.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD_HEAD + "modules:\n  - {name: a, entry: x.y:Z, computer: pc}\n")
    out = run_cli("check", str(bad))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{bad}:6: modules[0].entry: missing entry point" in out.stderr


def test_dexter_manifest_names_only_missing_entry_points() -> None:
    """dexter.yaml is correct but for modules not written yet, which are named as missing."""
    out = run_cli("check", "manifests/dexter.yaml")
    errors = [ln for ln in out.stderr.splitlines() if ln.startswith("error:")]
    assert all("missing entry point" in ln for ln in errors), errors
    if errors:
        assert out.returncode == 2 and "entry points missing" in out.stderr
    else:
        assert out.returncode == 0
    assert "computer" not in " ".join(errors)
