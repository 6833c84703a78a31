"""The scroll bar's keys as a pure function of key bytes, and the bar it draws."""

from __future__ import annotations

from logs.keys import Act, Action, actions, parse_time
from logs.tui import render_bar


def test_arrows_space_rate_and_step() -> None:
    acts, typed = actions(b" \x1b[C\x1b[D\x1b[1;2C\x1b[1;2D\x1b[A\x1b[B.q")
    assert acts == [Action(Act.TOGGLE_PAUSE), Action(Act.SEEK, 1), Action(Act.SEEK, -1),
                    Action(Act.SEEK, 10), Action(Act.SEEK, -10), Action(Act.FASTER),
                    Action(Act.SLOWER), Action(Act.STEP), Action(Act.QUIT)]
    assert typed == ""


def test_application_mode_arrows() -> None:
    assert actions(b"\x1bOC\x1bOA")[0] == [Action(Act.SEEK, 1), Action(Act.FASTER)]


def test_typed_time_jumps_and_dot_belongs_to_it() -> None:
    acts, typed = actions(b"1:0")
    assert acts == [] and typed == "1:0"
    acts, typed = actions(b"2.5\r", typed)  # split across two reads, as a terminal may send it
    assert acts == [Action(Act.JUMP, 62.5)] and typed == ""


def test_backspace_escape_and_garbage() -> None:
    assert actions(b"12\x7f\n") == ([Action(Act.JUMP, 1.0)], "")
    assert actions(b"\x1b", "42") == ([], "")  # Esc cancels the typed time
    assert actions(b"\x1b[Zx\r") == ([], "")  # unknown sequence, unknown key, empty Enter
    assert actions(b"\x03") == ([Action(Act.QUIT)], "")


def test_parse_time() -> None:
    assert parse_time("90") == 90 and parse_time("1:30") == 90 and parse_time("1:00:00") == 3600
    assert parse_time("a") is None and parse_time("1:2:3:4") is None and parse_time("-1") is None


def test_bar_fits_the_width_and_shows_position() -> None:
    line = render_bar(30.0, 60.0, 2.0, True, 80, typed="4", sent=12)
    assert len(line) <= 80 and "0:30.000 / 1:00.000" in line and "x2" in line
    assert "paused" in line and "go to: 4_" in line
    bar = line[line.index("[") + 1 : line.index("]")]
    assert abs(bar.count("#") - len(bar) / 2) <= 1
    assert render_bar(0, 0, 1, False, 40).startswith("[---")
