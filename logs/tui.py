"""The scroll bar in the terminal: a progress line and raw keys (thesis 5.1).

Raw (cbreak) mode is set with termios/tty and always restored, on exit, on an exception and on
SIGTERM. When stdout is not a terminal, plain progress lines are printed once a second instead.
"""

from __future__ import annotations

import os
import select
import sys
import termios
import threading
import time
import tty
from collections.abc import Callable
from typing import TextIO

from logs.keys import actions
from logs.player import Player

HELP = "space pause  ←/→ 1s  shift ←/→ 10s  ↑/↓ rate  . step  type a time + Enter  q quit"


def fmt_time(s: float) -> str:
    m, sec = divmod(max(0.0, s), 60)
    return f"{int(m):d}:{sec:06.3f}"


def render_bar(pos_s: float, dur_s: float, rate: float, paused: bool, width: int,
               typed: str = "", sent: int = 0) -> str:
    """One status line of exactly at most `width` characters."""
    state = "paused " if paused else "playing"
    tail = f" {fmt_time(pos_s)} / {fmt_time(dur_s)} x{rate:g} {state} {sent} msgs"
    if typed:
        tail += f"  go to: {typed}_"
    bar_w = max(10, width - len(tail) - 2)
    frac = 0.0 if dur_s <= 0 else min(1.0, max(0.0, pos_s / dur_s))
    filled = int(round(frac * bar_w))
    bar = "[" + "#" * filled + "-" * (bar_w - filled) + "]"
    return (bar + tail)[:width]


class RawKeys:
    """cbreak mode on `fd` for the life of the context; the old mode comes back on exit."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self._old: list | None = None

    def __enter__(self) -> RawKeys:
        self._old = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        return self

    def restore(self) -> None:
        if self._old is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._old)
            self._old = None

    def __exit__(self, *_exc: object) -> None:
        self.restore()


def _read_keys(fd: int, player: Player, stop: threading.Event, typed: list[str]) -> None:
    while not stop.is_set():
        ready, _, _ = select.select([fd], [], [], 0.05)
        if not ready:
            continue
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        acts, typed[0] = actions(data, typed[0])
        for a in acts:
            player.commands.put(a)


def run_tty(player: Player, out: TextIO, in_fd: int, stop: threading.Event,
            width: Callable[[], int]) -> None:
    """Play with the interactive bar; returns when playback ends or the user quits."""
    typed = [""]
    with RawKeys(in_fd):
        keys = threading.Thread(target=_read_keys, args=(in_fd, player, stop, typed), daemon=True)
        keys.start()
        play = threading.Thread(target=player.run, args=(stop,), daemon=True)
        play.start()
        out.write(HELP + "\n")
        try:
            while play.is_alive():
                line = render_bar((player.position() - player.t0) / 1e9, player.duration_ns / 1e9,
                                  player.rate, player.paused, width() - 1, typed[0], player.sent)
                out.write("\r" + line + "\x1b[K")
                out.flush()
                play.join(0.1)
        finally:
            stop.set()
            play.join(2.0)
            keys.join(1.0)
            out.write("\n")
            out.flush()


def run_plain(player: Player, out: TextIO, stop: threading.Event) -> None:
    """Play with one progress line per second (stdout is a file or a pipe)."""
    play = threading.Thread(target=player.run, args=(stop,), daemon=True)
    play.start()
    last = 0.0
    try:
        while play.is_alive():
            play.join(0.1)
            now = time.monotonic()
            if now - last >= 1.0 or not play.is_alive():
                last = now
                pos = (player.position() - player.t0) / 1e9
                out.write(f"{fmt_time(pos)} / {fmt_time(player.duration_ns / 1e9)} "
                          f"x{player.rate:g} {player.sent} msgs\n")
                out.flush()
    finally:
        stop.set()
        play.join(2.0)


def terminal_width() -> int:
    try:
        cols = os.get_terminal_size(sys.stdout.fileno()).columns
    except OSError:
        return 80
    return cols if cols >= 20 else 80  # a pty nobody sized says 0
