"""Pure parts of `ps`: merging tokens and statuses into rows, and drawing the table."""

from __future__ import annotations

from dexlaunch.session_view import merge
from dexlaunch.status_table import Row, render
from topics.messages import ModuleState, ModuleStatus


def status(module: str, pid: int, state: ModuleState = ModuleState.RUNNING, **kw) -> ModuleStatus:
    return ModuleStatus(stamp=1, module=module, computer="pc", pid=pid, state=state, **kw)


def test_merge_states() -> None:
    rows = merge(
        alive=[("pc", "fresh"), ("pc", "up")],
        statuses={("pc", "up"): status("up", 10, output_rates={"dex/tracker/output": 9.5}),
                  ("pc", "died"): status("died", 11)},
        launcher_says={("pc", "crashy"): status("crashy", 0, ModuleState.FAILED, restarts=5,
                                                message="gave up")})
    by = {r.module: r for r in rows}
    assert by["fresh"].state == "starting"  # token, no status yet
    assert by["up"].state == "running" and by["up"].rates == {"dex/tracker/output": (9.5, 10.0)}
    assert by["died"].state == "gone"  # a status, but its token went
    assert by["crashy"].state == "failed" and by["crashy"].restarts == 5
    assert by["crashy"].pid == 0 and by["crashy"].cpu_percent is None


def test_render_aligns_and_flags_slow_outputs() -> None:
    lines = render([Row("pc", "a", "running", pid=1, rates={"dex/x": (5.0, 10.0)}),
                    Row("pc", "longer_name", "failed", message="gave up")])
    assert lines[0].startswith("COMPUTER") and len(lines) == 3
    assert lines[1].index("running") == lines[2].index("failed")
    assert "x 5.0/10!" in lines[1] and "!" not in lines[2]
    assert all(len(ln) <= 40 for ln in render([Row("pc", "a", "running")], width=40))
