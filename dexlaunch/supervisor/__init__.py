"""The per-computer supervisor: one OS process per module, restart, watchdog, shutdown.

Import the parts (launcher, slot, policy, zygote) directly; this package imports nothing so
that `dexlaunch up` can start the zygote before it imports anything heavy.
"""
