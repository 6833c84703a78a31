"""Line splitting shared by the RNDF and MDF parsers.

The real files (see /work/shared/data/rndf) use CRLF or LF, tabs or runs of spaces, trailing
blanks and `/* ... */` comments, alone on a line or after the values; all of that is tolerated.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from modules.roadnet.errors import IssueLog

# ASCII digits only: `re`'s \d and int() also take full-width and other Unicode digits, and
# int() takes `1_0` and `+3`; none of that is a number in a route file.
_WID = re.compile(r"[0-9]+\.[0-9]+\.[0-9]+")
_LID = re.compile(r"[0-9]+\.[0-9]+")
_WHOLE = re.compile(r"-?[0-9]+")
_DECIMAL = re.compile(r"-?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?")

#: `progress` is told the fraction of the text read once every this many lines.
PROGRESS_LINES = 4096

Progress = Callable[[float], None]


@dataclass(frozen=True, slots=True)  # slots: a big RNDF has a million of these
class Line:
    number: int  # 1-based physical line
    tokens: tuple[str, ...]

    @property
    def text(self) -> str:
        return " ".join(self.tokens)

    @property
    def keyword(self) -> str:
        return self.tokens[0]


def physical_lines(text: str, progress: Progress | None = None) -> Iterator[str]:
    """The lines of `text`, split at LF only, a CR before it dropped, one at a time.

    Only LF ends a line, so line numbers are those of `grep -n` and editors: `str.splitlines`
    also breaks at form feeds, U+0085, U+2028 and others, which are blanks here. A file with
    CR but no LF anywhere (old Mac line ends) is split at CR. Lazily, so a big file is never
    held twice as a list of lines.
    """
    end_of_line = line_end(text)
    start, size = 0, max(len(text), 1)
    for count in itertools.count(1):
        end = text.find(end_of_line, start)
        if end < 0:
            break
        yield text[start:end].removesuffix("\r")
        start = end + 1
        if progress is not None and count % PROGRESS_LINES == 0:
            progress(start / size)
    if start < len(text):  # the last line has no line end
        yield text[start:]
    if progress is not None:
        progress(1.0)


def line_end(text: str) -> str:
    """LF, or CR for a file that has CR but no LF anywhere."""
    return "\n" if "\n" in text or "\r" not in text else "\r"


def last_line(text: str) -> int:
    """The number of the last line (where an error about the end of the file is reported)."""
    return text.count(line_end(text)) + 1


def lines(text: str, log: IssueLog, progress: Progress | None = None) -> Iterator[Line]:
    """Non-blank lines with `/* ... */` comments removed, numbered as `grep -n` does.

    Comments end at the end of their line: the real files never continue one, and a C-style
    runaway comment would swallow the rest of the file into a cascade of errors. An unclosed
    `/*` is one error at its line. A UTF-8 byte order mark at the start (Windows editors
    write one) is not part of the first line. `progress(fraction)` is called every
    `PROGRESS_LINES` lines with the fraction of the text read.
    """
    for number, raw in enumerate(physical_lines(text.removeprefix("\ufeff"), progress), start=1):
        kept: list[str] = []
        rest = raw
        while (start := rest.find("/*")) >= 0:
            kept.append(rest[:start])
            end = rest.find("*/", start + 2)
            if end < 0:
                log.error(number, raw.strip(), "comment is not closed with */ on its line")
                rest = ""
                break
            rest = rest[end + 2 :]
        kept.append(rest)
        tokens = tuple("".join(kept).split())
        if tokens:
            yield Line(number, tokens)


def is_wid(token: str) -> bool:
    return _WID.fullmatch(token) is not None


def is_lane_id(token: str) -> bool:
    return _LID.fullmatch(token) is not None


def is_whole(token: str) -> bool:
    """ASCII digits, with an optional leading '-' (the caller says whether negatives are allowed)."""
    return _WHOLE.fullmatch(token) is not None


def is_decimal(token: str) -> bool:
    """A plain decimal number in ASCII: `-98.6070`, `25`, `1e3`; no `+`, `_`, `inf` or `nan`."""
    return _DECIMAL.fullmatch(token) is not None
