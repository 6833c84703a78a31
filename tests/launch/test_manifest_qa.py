"""Manifest checks found missing in QA: where a `remap` points, and `env` variable names
(both passed `check`, then `up` crash-looped the module with a traceback)."""

from __future__ import annotations

from pathlib import Path

from tests.launch.test_check_edges import bad
from tests.launch.test_manifest import GOOD_HEAD, has, problems

MODULE = """  - name: {name}
    entry: tests.bus.sample_modules:Ticker
    computer: pc
"""


def manifest(tmp_path: Path, *settings: str) -> Path:
    """One module per setting (a YAML line below the module), from line 6 on, 4 lines each."""
    m = tmp_path / "m.yaml"
    m.write_text(GOOD_HEAD + "modules:\n" + "".join(
        MODULE.format(name=f"m{i}") + f"    {s}\n" for i, s in enumerate(settings)))
    return m


def test_remap_targets_must_be_concrete_keys_of_the_same_model(tmp_path: Path) -> None:
    m = manifest(tmp_path,
                 'remap: {"dex/vehicle/state": "dex/vehicle/#"}',
                 'remap: {"dex/vehicle/state": "dex/status/v4"}',
                 'remap: {"dex/vehicle/state": "dex/vehicle/*"}',
                 'remap: {"dex/vehicle/state": "dex/vehicle//state"}',
                 'remap: {"dex/vehicle/state": "dex/vehicle/**"}',
                 'remap: {"dex/vehicle/state": "dex/$v/state"}',
                 'remap: {"dex/vehicle/state": "dex/vehicle/st?te"}',
                 'remap: {"dex/vehicle/state": ""}',
                 # good: same model, and a target the registry does not know
                 'remap: {"dex/detect/a/lines": "dex/detect/b/lines", "dex/clock": "x/clock"}')
    found = problems(m, entries=False)
    for i, target in enumerate(["dex/vehicle/#", "dex/status/v4", "dex/vehicle/*",
                                "dex/vehicle//state", "dex/vehicle/**", "dex/$v/state",
                                "dex/vehicle/st?te", ""]):
        assert has(found, f"m.yaml:{9 + 4 * i}:", f"modules[{i}].remap.dex/vehicle/state",
                   f"module 'm{i}'", f"{target!r}"), (target, found)
    assert has(found, "m.yaml:13:", "PhysicalState", "ModuleStatus")
    assert has(found, "m.yaml:9:", "not a concrete key")
    assert len(found) == 8, found


def test_env_names_must_be_variable_names(tmp_path: Path) -> None:
    m = manifest(tmp_path,
                 'env: {"B=C": x}',
                 'env: {"": y}',
                 'env: {"1X": y}',
                 'env: {GOOD_1: "a\\0b"}',
                 'env: {_OK: "1", OMP_NUM_THREADS: "1"}')
    d = tmp_path / "d.yaml"
    d.write_text(GOOD_HEAD + 'defaults:\n  env: {"A B": z}\nmodules:\n' + MODULE.format(name="m"))
    found = problems(m, entries=False)
    assert has(found, "m.yaml:9:", "modules[0].env.B=C", "not a valid environment variable name")
    assert has(found, "m.yaml:13:", "modules[1].env", "not a valid environment variable name")
    assert has(found, "m.yaml:17:", "modules[2].env.1X", "not a valid environment variable name")
    assert has(found, "m.yaml:21:", "modules[3].env.GOOD_1", "NUL")
    assert len(found) == 4, found
    assert has(problems(d, entries=False), "d.yaml:6:", "defaults.env.A B",
               "not a valid environment variable name")


def test_check_cli_refuses_bad_remap_and_env(tmp_path: Path) -> None:
    m = manifest(tmp_path, 'remap: {"dex/vehicle/state": "dex/status/v4"}', 'env: {"B=C": x}')
    err = bad(m)
    assert f"{m}:9: modules[0].remap.dex/vehicle/state: module 'm0'" in err
    assert f"{m}:13: modules[1].env.B=C:" in err
