"""The status table of `dexlaunch up` and `dexlaunch ps`: rows in, text out (pure)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class Row:
    computer: str
    module: str
    state: str
    pid: int = 0
    uptime_s: float | None = None
    restarts: int = 0
    rates: dict[str, tuple[float, float]] = field(default_factory=dict)  # topic -> (Hz, expected)
    stale_inputs: list[str] = field(default_factory=list)
    dropped: int = 0
    malformed: int = 0
    timeouts: int = 0
    cpu_percent: float | None = None
    message: str = ""

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["rates"] = {k: {"hz": hz, "expected_hz": exp} for k, (hz, exp) in self.rates.items()}
        return d


COLUMNS = ("COMPUTER", "MODULE", "STATE", "PID", "UPTIME", "RST", "OUTPUT Hz (expected)",
           "STALE INPUTS", "DROP", "BAD", "CPU%", "MESSAGE")


def printable(text: object) -> str:
    """Text from the wire, safe for a terminal: control and other unprintable characters
    escaped as repr() writes them (\\n, \\x1b, \\u200b)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def _finite(x: float | None) -> bool:
    return x is not None and math.isfinite(x)


def _uptime(s: float | None) -> str:
    if s is None or not math.isfinite(s):
        return "-"
    s = int(s)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def _rates(rates: dict[str, tuple[float, float]]) -> str:
    parts = []
    for key, (hz, exp) in sorted(rates.items()):
        short = printable(key.removeprefix("dex/"))
        if not _finite(hz):
            parts.append(f"{short} -" + (f"/{exp:g}" if exp else ""))
            continue
        parts.append(f"{short} {hz:.1f}" + (f"/{exp:g}" if exp else "") + ("!" if exp and hz < 0.8 * exp else ""))
    return ", ".join(parts) or "-"


def cells(r: Row) -> list[str]:
    """The row's cells; text from the wire escaped, non-finite numbers as '-'."""
    stale = ", ".join(printable(s.removeprefix("dex/")) for s in r.stale_inputs)
    return [printable(r.computer), printable(r.module), printable(r.state), str(r.pid or "-"),
            _uptime(r.uptime_s), str(r.restarts), _rates(r.rates), stale or "-",
            str(r.dropped), str(r.malformed),
            f"{r.cpu_percent:.1f}" if _finite(r.cpu_percent) else "-", printable(r.message)]


def render(rows: list[Row], width: int = 200) -> list[str]:
    """Aligned lines, a header first; each line cut to `width` characters."""
    table = [list(COLUMNS)] + [cells(r) for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(COLUMNS) - 1)]
    out = []
    for row in table:
        line = "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[-1]
        out.append(line.rstrip()[:width])
    return out
