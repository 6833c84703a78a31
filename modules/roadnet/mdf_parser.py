"""MDF parser: DARPA Mission Data File, the checkpoint sequence and speed limits of a mission
over an RNDF (thesis 5.1: the Route Planner plans "to reach a target checkpoint").

`check_mdf_against` cross-checks a mission with its RNDF: every checkpoint and speed-limit id
must exist there.
"""

from __future__ import annotations

import math
from pathlib import Path

from modules.roadnet.errors import IssueLog, MdfError
from modules.roadnet.lexer import Line, is_decimal, is_whole, last_line, lines
from modules.roadnet.model import Mdf, Rndf, SpeedLimit

_HEADER = ("MDF_name", "RNDF", "format_version", "creation_date")


class _MdfParser:
    def __init__(self, text: str, path: str) -> None:
        self.log = IssueLog(path)
        self.lines = list(lines(text, self.log))
        self.pos = 0
        self.mdf = Mdf(path=str(path), name="", rndf_name="")
        self.last_line = last_line(text)

    def _next(self) -> Line | None:
        line = self.lines[self.pos] if self.pos < len(self.lines) else None
        self.pos += 1
        return line

    def _number(self, line: Line, token: str, what: str, integer: bool) -> float | None:
        # ASCII only, as in the RNDF: int() and float() would take `1_0`, `+3`, full-width digits.
        if not (is_whole(token) if integer else is_decimal(token)):
            if not integer and token.lower().lstrip("+-") in ("inf", "infinity", "nan"):
                self.log.error(line.number, line.text, f"{what} must be finite, not {token!r}")
            else:
                self.log.error(line.number, line.text,
                               f"{what} must be a {'whole ' if integer else ''}number, not {token!r}")
            return None
        value = int(token) if integer else float(token)
        if not math.isfinite(value):
            self.log.error(line.number, line.text, f"{what} must be finite, not {token!r}")
            return None
        if value < 0:
            self.log.error(line.number, line.text, f"{what} must not be negative")
            return None
        return value

    def _list(self, name: str, count_key: str, width: int) -> list[tuple[Line, tuple[str, ...]]]:
        """`name`, `count_key N`, N rows of `width` values, `end_<name>`."""
        head = self._next()
        if head is None or head.tokens != (name,):
            self._fail(head, f"expected {name}")
            return []
        count_line = self._next()
        declared = None
        if count_line is None or count_line.keyword != count_key or len(count_line.tokens) != 2:
            self._fail(count_line, f"expected {count_key} N")
        else:
            declared = self._number(count_line, count_line.tokens[1], count_key, integer=True)
        rows: list[tuple[Line, tuple[str, ...]]] = []
        while (line := self._next()) is not None and line.keyword != f"end_{name}":
            if line.keyword in ("speed_limits", "end_file", "checkpoints"):
                self.log.error(line.number, line.text, f"{name} is not closed by end_{name} before this line")
                self.pos -= 1
                break
            if len(line.tokens) != width:
                self.log.error(line.number, line.text, f"a {name} row has {width} value(s), found {len(line.tokens)}")
                continue
            rows.append((line, line.tokens))
        if line is None:
            self.log.error(self.last_line, "", f"{name} is not closed by end_{name}")
        if declared is not None and count_line is not None and declared != len(rows):
            self.log.error(count_line.number, count_line.text, f"{count_key} says {declared} but {len(rows)} found")
        return rows

    def _fail(self, line: Line | None, reason: str) -> None:
        if line is None:
            self.log.error(self.last_line, "", f"{reason}, found the end of the file")
        else:
            self.log.error(line.number, line.text, reason)

    def parse(self) -> Mdf:
        mdf = self.mdf
        while (line := self._next()) is not None and line.keyword in _HEADER:
            if len(line.tokens) != 2:
                self.log.error(line.number, line.text, f"{line.keyword} takes one value")
                continue
            if (first := mdf.header_lines.get(line.keyword)) is not None:
                # Which of the two was meant is a guess (a copy-paste of two missions?): refuse,
                # in the words of the RNDF header's check.
                self.log.error(line.number, line.text, f"{line.keyword} repeated (first on line {first})")
                continue
            value = line.tokens[1]
            mdf.header_lines[line.keyword] = line.number
            if line.keyword == "MDF_name":
                mdf.name = value
            elif line.keyword == "RNDF":
                mdf.rndf_name = value
            elif line.keyword == "format_version":
                mdf.format_version = value
            else:
                mdf.creation_date = value
        self.pos -= 1
        if not mdf.name:
            self.log.error(1, "", "the file has no MDF_name line")
        for row_line, (tok,) in self._list("checkpoints", "num_checkpoints", 1):
            n = self._number(row_line, tok, "checkpoint", integer=True)
            if n is not None:
                mdf.checkpoints.append(int(n))
                mdf.checkpoint_lines.append(row_line.number)
        limit_lines: dict[int, int] = {}
        for row_line, (id_s, lo_s, hi_s) in self._list("speed_limits", "num_speed_limits", 3):
            vals = [self._number(row_line, t, w, integer=(w == "id")) for t, w in
                    ((id_s, "id"), (lo_s, "min_speed"), (hi_s, "max_speed"))]
            if None in vals:
                continue
            sid, lo, hi = vals
            key = int(sid or 0)
            if key in limit_lines:  # which of the two would hold is a guess: refuse both
                self.log.error(row_line.number, row_line.text,
                               f"a second speed limit for segment/zone {key} (first on line {limit_lines[key]})")
                continue
            limit_lines[key] = row_line.number
            if hi and lo is not None and lo > hi:  # 0 max means "no limit given"
                self.log.error(row_line.number, row_line.text, f"min_speed {lo} is above max_speed {hi}")
            mdf.speed_limits.append(SpeedLimit(int(sid or 0), float(lo or 0), float(hi or 0), row_line.number))
        end = self._next()
        if end is None or end.tokens != ("end_file",):
            self._fail(end, "expected end_file")
        elif (extra := self._next()) is not None:
            self.log.error(extra.number, extra.text, "text after end_file")
        mdf.warnings = self.log.warnings
        return mdf


def parse_mdf(text: str, path: str | Path = "<string>") -> Mdf:
    parser = _MdfParser(text, str(path))
    mdf = parser.parse()
    if parser.log.errors:
        raise MdfError(parser.log.errors)
    return mdf


def load_mdf(path: str | Path) -> Mdf:
    p = Path(path)
    return parse_mdf(p.read_bytes().decode("utf-8", errors="replace"), p)


def check_mdf_against(mdf: Mdf, rndf: Rndf) -> None:
    """Raise MdfError if the mission names checkpoints or segments its RNDF does not have."""
    log = IssueLog(mdf.path)
    if mdf.rndf_name and rndf.name and mdf.rndf_name != rndf.name:
        log.warn(mdf.header_lines.get("RNDF", 1), f"RNDF {mdf.rndf_name}", f"mission is for RNDF {mdf.rndf_name!r}, not {rndf.name!r}")
    numbers = rndf.checkpoint_waypoints()
    for n, line in zip(mdf.checkpoints, mdf.checkpoint_lines, strict=True):
        if n not in numbers:
            log.error(line, str(n), f"checkpoint {n} is not in {rndf.path}")
    ids = {s.id for s in rndf.segments} | {z.id for z in rndf.zones}
    for lim in mdf.speed_limits:
        if lim.id not in ids:
            log.error(lim.line, f"{lim.id} {lim.min_mph:g} {lim.max_mph:g}", f"speed limit for segment/zone {lim.id}, which is not in {rndf.path}")
    mdf.warnings.extend(log.warnings)
    if log.errors:
        raise MdfError(log.errors)
