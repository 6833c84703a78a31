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
    """Non-blank lines with comments removed. An unclosed comment is an error at its start."""
    in_comment_since = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        kept: list[str] = []
        rest = raw
        while rest:
            if in_comment_since:
                end = rest.find("*/")
                if end < 0:
                    rest = ""
                    break
                rest = rest[end + 2 :]
                in_comment_since = 0
            else:
                start = rest.find("/*")
                if start < 0:
                    kept.append(rest)
                    break
                kept.append(rest[:start])
                rest = rest[start + 2 :]
                in_comment_since = number
        tokens = tuple("".join(kept).split())
        if tokens:
            yield Line(number, tokens)
    if in_comment_since:
        log.error(in_comment_since, "/*", "comment is never closed with */")


def is_wid(token: str) -> bool:
    return bool(_WID.match(token))


def is_lane_id(token: str) -> bool:
    return bool(_LID.match(token))
