"""topics/yamlcheck.py and the YAML readers that use it: duplicate keys, aliases that recurse
and aliases that expand too far are refused with the line, by every reader of the stack."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from dexlaunch.commands.pub import parse_fields
from dexlaunch.manifest.yamlloc import load_located
from hal.sim.yaml_lines import ScenarioError, load_yaml_with_lines
from modules.detect_common.context import ContextFileError, load_context
from modules.lanegeom.calibration_io import CalibrationError, parse_calibration
from topics.yamlcheck import duplicate_keys, over_expanded, recursive_alias, yaml_problem

RECURSIVE = "calibration_id: c\nstraight: true\nlist: &x [1, *x]\n"
# Nine aliases of nine aliases ... nine levels deep: 9**9 values once expanded.
LAUGHS = "calibration_id: c\nl0: &l0 [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 9))
DUPLICATE = "calibration_id: c\nnested:\n  a: 1\n  'a': 2\n"


def compose(text: str) -> yaml.Node:
    return yaml.compose(text, Loader=yaml.SafeLoader)


def test_duplicate_keys_are_found_in_file_order_with_their_path() -> None:
    text = "a:\n  x: 1\n  x: 2\na: 3\nb: &r [1, {k: 1, 'k': 2}]\nc: *r\n"
    found = duplicate_keys(compose(text))
    assert [(d.line, d.column, d.dotted) for d in found] == [(3, 3, "a.x"), (4, 1, "a"),
                                                             (5, 18, "b.1.k")]
    assert found[0].message == "duplicate key 'x'; first given at line 2"
    assert duplicate_keys(compose("a: 1\nb: {a: 2}\n")) == []  # other mappings may share keys
    assert duplicate_keys(None) == []


def test_recursion_and_expansion_are_found_and_shared_aliases_are_not() -> None:
    assert recursive_alias(compose("a: &x [1]\nb: *x\nc: [*x, *x]\n")) is None
    loop = recursive_alias(compose("a:\n  b: &y {c: [1, *y]}\n"))
    assert loop is not None and (loop.line, loop.column) == (2, 6)
    assert over_expanded(compose(LAUGHS)) is not None
    assert over_expanded(compose(LAUGHS), max_values=10**9) is None
    small = "a: &a [1, 2, 3]\nb: [*a, *a, *a]\n"  # root, 2 keys, a: 1 + 3, b: 1 + 3 * 4
    assert over_expanded(compose(small), max_values=20) is None
    assert over_expanded(compose(small), max_values=19) is not None
    deep = "[" * 20000 + "]" * 20000
    with pytest.raises(RecursionError):  # PyYAML's composer itself cannot take this ...
        compose(deep)
    # ... but our walks are iterative: a long chain of nodes built by hand is fine.
    node: yaml.Node = yaml.SequenceNode("tag:yaml.org,2002:seq", [])
    for _ in range(20000):
        node = yaml.SequenceNode("tag:yaml.org,2002:seq", [node])
    assert yaml_problem(node) is None


def _calibration(text: str, tmp: Path) -> None:
    parse_calibration(text, "c.yaml")


def _context(text: str, tmp: Path) -> None:
    (tmp / "c.yaml").write_text(text)
    load_context(tmp / "c.yaml")


def _scenario(text: str, tmp: Path) -> None:
    (tmp / "c.yaml").write_text(text)
    load_yaml_with_lines(tmp / "c.yaml")


def _pub(text: str, tmp: Path) -> None:
    parse_fields(text)


def _manifest(text: str, tmp: Path) -> None:
    (tmp / "c.yaml").write_text(text)
    _doc, problems = load_located(tmp / "c.yaml")
    if problems:
        raise ValueError("\n".join(str(p) for p in problems))


READERS: dict[str, tuple[Callable[[str, Path], None], type[Exception]]] = {
    "calibration": (_calibration, CalibrationError),
    "road context": (_context, ContextFileError),
    "scenario": (_scenario, ScenarioError),
    "pub message": (_pub, yaml.MarkedYAMLError),
    "manifest": (_manifest, ValueError),
}


@pytest.mark.timeout(30)  # before: the line maps and pydantic walked 9**9 values
@pytest.mark.parametrize("reader", READERS)
@pytest.mark.parametrize(("text", "line", "words"), [
    # l6 (line 8) is the first value over a million: 9**7 once expanded
    (RECURSIVE, 3, "recursive alias"), (LAUGHS, 8, "aliases expanding too far"),
    (DUPLICATE, 4, "duplicate key 'a'; first given at line 3")])
def test_every_yaml_reader_refuses_with_the_line(reader: str, text: str, line: int, words: str,
                                                 tmp_path: Path) -> None:
    read, error = READERS[reader]
    with pytest.raises(error) as exc:
        read(text, tmp_path)
    said = str(exc.value)
    assert words in said, said
    assert re.search(rf"(:{line}:|line {line}\b)", said), said


def test_attach_param_values_are_checked_as_well() -> None:
    from dexlaunch.attach import AttachError, parse_overrides

    assert parse_overrides(["rate_hz=5", "gains=[1, 2]"]) == {"rate_hz": 5, "gains": [1, 2]}
    for item, words in [("x={a: 1, a: 2}", "duplicate key 'a'"),
                        ("x=&a [*a]", "recursive alias")]:
        with pytest.raises(AttachError, match=re.escape(f"--param {item!r}: {words}")):
            parse_overrides([item])
