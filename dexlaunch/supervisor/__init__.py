"""The per-computer supervisor: one OS process per module, restart, watchdog, shutdown."""

from dexlaunch.supervisor.launcher import Launcher, Placement, attach_key, launcher_key
from dexlaunch.supervisor.policy import Decision, RestartTracker
from dexlaunch.supervisor.slot import Slot

__all__ = ["Decision", "Launcher", "Placement", "RestartTracker", "Slot", "attach_key",
           "launcher_key"]
