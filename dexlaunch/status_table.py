"""The status table of `dexlaunch up` and `dexlaunch ps`: rows in, text out (pure)."""

from __future__ import annotations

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


def _uptime(s: float | None) -> str:
    if s is None:
        return "-"
    s = int(s)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def _rates(rates: dict[str, tuple[float, float]]) -> str:
    parts = []
    for key, (hz, exp) in sorted(rates.items()):
        short = key.removeprefix("dex/")
        parts.append(f"{short} {hz:.1f}" + (f"/{exp:g}" if exp else "") + ("!" if exp and hz < 0.8 * exp else ""))
    return ", ".join(parts) or "-"


def cells(r: Row) -> list[str]:
    return [r.computer, r.module, r.state, str(r.pid or "-"), _uptime(r.uptime_s), str(r.restarts),
            _rates(r.rates), ", ".join(s.removeprefix("dex/") for s in r.stale_inputs) or "-",
            str(r.dropped), str(r.malformed),
            "-" if r.cpu_percent is None else f"{r.cpu_percent:.1f}", r.message]


def render(rows: list[Row], width: int = 200) -> list[str]:
    """Aligned lines, a header first; each line cut to `width` characters."""
    table = [list(COLUMNS)] + [cells(r) for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(COLUMNS) - 1)]
    out = []
    for row in table:
        line = "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[-1]
        out.append(line.rstrip()[:width])
    return out
