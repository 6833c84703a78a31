"""`dexlaunch check` on hostile input: every problem a clear error with file:line, exit 2,
never a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO

COMPUTERS = """computers:
  - name: pc
    listen: [tcp/127.0.0.1:7811]
"""


def check(path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "check", "--no-entries", str(path)],
                          cwd=REPO, capture_output=True, text=True, timeout=60)


def bad(path: Path) -> str:
    r = check(path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    return r.stderr


def test_not_utf8_names_the_file(tmp_path: Path) -> None:
    f = tmp_path / "b.yaml"
    f.write_bytes(b"\xff\xfe bad")
    assert f"{f}:1: not UTF-8 text" in bad(f)


def test_not_utf8_included_file_is_named(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_bytes(b"session: s\n# caf\xe9\n")
    top = tmp_path / "top.yaml"
    top.write_text("include: base.yaml\n" + COMPUTERS)
    assert f"{tmp_path / 'base.yaml'}:2: not UTF-8 text" in bad(top)


def test_computers_not_a_list(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text("session: t\ncomputers: 5\nmodules: []\n")
    err = bad(f)
    assert f"{f}:2: computers: must be a list (value: 5)" in err


def test_other_top_level_keys_of_the_wrong_type(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text("session: t\ncomputers: {a: 1}\nrecorders: 7\ndefaults: [1]\n")
    err = bad(f)
    assert f"{f}:2: computers: must be a list" in err
    assert f"{f}:3: recorders: must be a list (value: 7)" in err
    assert f"{f}:4: defaults:" in err


def test_hostnames_not_a_list(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text("session: t\ncomputers:\n  - name: a\n    listen: [tcp/127.0.0.1:7811]\n"
                 "    hostnames: 5\n")
    assert f"{f}:5: computers[0].hostnames" in bad(f)


def test_recursive_alias_is_named_with_its_line(tmp_path: Path) -> None:
    f = tmp_path / "r.yaml"
    f.write_text("a: &a [*a]\n")
    assert f"{f}:1: recursive alias" in bad(f)
    g = tmp_path / "r2.yaml"
    g.write_text("session: t\n" + COMPUTERS + "modules:\n  - &m\n    name: x\n    params: {p: *m}\n")
    assert f"{g}:6: recursive alias" in bad(g)


def test_alias_bomb_is_bounded(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    f = tmp_path / "bomb.yaml"
    f.write_text("\n".join(lines) + "\n")
    assert "aliases expanding too far" in bad(f)


def test_deep_nesting_is_an_error(tmp_path: Path) -> None:
    f = tmp_path / "deep.yaml"
    f.write_text("a: " + "[" * 3000 + "]" * 3000 + "\n")
    assert "nested too deeply" in bad(f)


def test_non_finite_floats_are_refused(tmp_path: Path) -> None:
    f = tmp_path / "inf.yaml"
    f.write_text("session: t\ngrace_s: 1e999\n" + COMPUTERS + """modules:
  - name: x
    entry: dexlaunch.demo:DemoDetector
    computer: pc
    startup_s: .inf
    watchdog_s: .nan
    timeouts: {dex/vehicle/state: .inf}
    restart: {window_s: .nan, backoff_s: -.inf}
""")
    err = bad(f)
    assert f"{f}:2: grace_s: Input should be a finite number (value: '1e999')" in err
    for line, where in ((10, "startup_s"), (11, "watchdog_s"), (12, "timeouts"),
                        (13, "restart.window_s"), (13, "restart.backoff_s")):
        assert f"{f}:{line}: modules[0].{where}" in err, err
    assert err.count("finite number") == 6, err


def test_remove_must_be_true_and_needs_a_name(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text("session: t\n" + COMPUTERS
                                        + "  - name: b\n    listen: [tcp/127.0.0.1:7812]\n")
    top = tmp_path / "top.yaml"
    top.write_text("include: base.yaml\ncomputers:\n  - name: b\n    remove: yes please\n"
                   "  - remove: true\n  - name: zz\n    remove: true\n")
    err = bad(top)
    assert f"{top}:4: computers[0].remove: remove must be true" in err
    assert "'yes please'" in err and "unknown setting" not in err
    assert f"{top}:5: computers[1]: remove: true needs the name of the entry" in err
    assert "None" not in err
    assert f"{top}:6: name 'zz': remove: nothing of that name to remove" in err


def test_remove_in_a_manifest_without_includes(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text("session: t\n" + COMPUTERS + "  - remove: true\n  - name: q\n    remove: no\n")
    err = bad(f)
    assert f"{f}:5: computers[1]: remove: true needs the name" in err
    assert f"{f}:7: computers[2].remove: remove must be true" in err
    assert "unknown setting" not in err


def test_include_folder_and_empty_name(tmp_path: Path) -> None:
    (tmp_path / "somefolder").mkdir()
    f = tmp_path / "m.yaml"
    f.write_text('include: [somefolder, "", 5]\nsession: t\n' + COMPUTERS)
    err = bad(f)
    assert f"include: is a folder, not a file (value: '{tmp_path / 'somefolder'}')" in err
    assert "include: empty file name (value: '')" in err
    assert "include: must be a file name (value: 5)" in err
    assert "no such file" not in err
    g = tmp_path / "g.yaml"
    g.write_text('include: ""\n')
    assert f"{g}:1: include: empty file name" in bad(g)


def test_good_manifest_still_passes(tmp_path: Path) -> None:
    f = tmp_path / "ok.yaml"
    f.write_text("session: t\ngrace_s: 2.5\n" + COMPUTERS)
    r = check(f)
    assert r.returncode == 0 and "ok: session t" in r.stdout, r.stderr
