"""The restart policy core: never / on-failure / always, the window, the backoff."""

from __future__ import annotations

from dexlaunch.manifest import Restart
from dexlaunch.supervisor.policy import RestartTracker


def test_on_failure_restarts_crashes_with_doubling_backoff_then_gives_up() -> None:
    t = RestartTracker(Restart(policy="on-failure", max_restarts=3, window_s=10, backoff_s=0.5,
                               backoff_max_s=1.5))
    delays = [t.on_exit(float(i), True, "crash") for i in range(4)]
    assert [d.restart for d in delays] == [True, True, True, False]
    assert [d.delay_s for d in delays[:3]] == [0.5, 1.0, 1.5]
    assert delays[3].failed and "gave up after 3 restarts" in delays[3].reason


def test_the_window_forgets_old_restarts() -> None:
    t = RestartTracker(Restart(max_restarts=1, window_s=5, backoff_s=0.1))
    assert t.on_exit(0.0, True, "crash").restart
    assert not t.on_exit(1.0, True, "crash").restart
    again = t.on_exit(7.0, True, "crash")
    assert again.restart and again.delay_s == 0.1


def test_clean_exit_and_never() -> None:
    assert not RestartTracker(Restart(policy="on-failure")).on_exit(0, False, "exit 0").restart
    assert RestartTracker(Restart(policy="always")).on_exit(0, False, "exit 0").restart
    never = RestartTracker(Restart(policy="never")).on_exit(0, True, "crash")
    assert not never.restart and never.failed
