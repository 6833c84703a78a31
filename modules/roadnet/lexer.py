"""Line splitting shared by the RNDF and MDF parsers.

The real files (see /work/shared/data/rndf) use CRLF or LF, tabs or runs of spaces, trailing
blanks and `/* ... */` comments, alone on a line or after the values; all of that is tolerated.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

from modules.roadnet.errors import IssueLog

_WID = re.compile(r"^\d+\.\d+\.\d+$")
_LID = re.compile(r"^\d+\.\d+$")


@dataclass(frozen=True)
class Line:
    number: int  # 1-based physical line
    tokens: tuple[str, ...]

    @property
    def text(self) -> str:
        return " ".join(self.tokens)

    @property
    def keyword(self) -> str:
        return self.tokens[0]


def lines(text: str, log: IssueLog) -> Iterator[Line]:
    """Non-blank lines with `/* ... */` comments removed.

    Comments end at the end of their line: the real files never continue one, and a C-style
    runaway comment would swallow the rest of the file into a cascade of errors. An unclosed
    `/*` is one error at its line. A UTF-8 byte order mark at the start (Windows editors
    write one) is not part of the first line.
    """
    for number, raw in enumerate(text.removeprefix("\ufeff").splitlines(), start=1):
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
    return bool(_WID.match(token))


def is_lane_id(token: str) -> bool:
    return bool(_LID.match(token))
