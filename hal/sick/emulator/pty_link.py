"""A pseudo-terminal with a symlink at a chosen path, so any serial driver can open the path.

A pty ignores baud rates, but its termios settings are shared by both ends: the emulator keeps
the slave open and reads the speed the host last set on it (`host_baud`). That is how the line
model knows whether host and device agree.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import termios
import tty
from pathlib import Path

_SPEEDS = {getattr(termios, f"B{b}"): b for b in (1200, 2400, 4800, 9600, 19200, 38400, 57600,
                                                   115200, 230400, 460800, 500000, 921600)
           if hasattr(termios, f"B{b}")}


class LinkError(OSError):
    pass


class PtyLink:
    def __init__(self, link: str | os.PathLike[str]) -> None:
        self.link = Path(link)
        if self.link.exists() and not self.link.is_symlink():
            raise LinkError(f"{self.link} exists and is not a symlink; refusing to replace it")
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        attrs = termios.tcgetattr(self.slave)
        attrs[4] = attrs[5] = termios.B9600  # a fresh port, like a fresh device, at 9600
        termios.tcsetattr(self.slave, termios.TCSANOW, attrs)
        flags = fcntl.fcntl(self.master, fcntl.F_GETFL)
        fcntl.fcntl(self.master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
        self.slave_name = os.ttyname(self.slave)
        tmp = self.link.with_name(f".{self.link.name}.{os.getpid()}.tmp")
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        os.symlink(self.slave_name, tmp)
        os.replace(tmp, self.link)  # atomic: a driver never sees the path half-made

    def host_baud(self) -> int:
        """The speed the host's end is set to (0 if unknown)."""
        try:
            return _SPEEDS.get(termios.tcgetattr(self.slave)[5], 0)
        except termios.error:
            return 0

    def close(self) -> None:
        with contextlib.suppress(OSError):
            if self.link.is_symlink() and os.readlink(self.link) == self.slave_name:
                self.link.unlink()
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)
