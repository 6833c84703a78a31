"""Errors and warnings of the RNDF/MDF parser: each names the file, the line and its text."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Issue:
    """One problem in a route file: where it is, what the line says and why it is wrong."""

    path: str
    line: int  # 1-based; 0 when the problem is about the whole file (e.g. a missing end_file)
    text: str  # the offending line, comments and surrounding blanks removed
    reason: str

    def __str__(self) -> str:
        shown = f": {self.text!r}" if self.text else ""
        return f"{self.path}:{self.line}: {self.reason}{shown}"


class RouteFileError(ValueError):
    """A route file that cannot be used. Carries every error found, not just the first.

    `path`, `line`, `text` and `reason` are those of the first error; `errors` holds them all.
    """

    def __init__(self, errors: list[Issue]) -> None:
        if not errors:
            raise ValueError("RouteFileError needs at least one Issue")
        self.errors = list(errors)
        first = self.errors[0]
        self.path, self.line, self.text, self.reason = first.path, first.line, first.text, first.reason
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        super().__init__(f"{first}{more}")

    def report(self) -> str:
        """All errors, one per line."""
        return "\n".join(str(e) for e in self.errors)


class RndfError(RouteFileError):
    """An invalid Route Network Definition File."""


class MdfError(RouteFileError):
    """An invalid Mission Data File."""


class IssueLog:
    """Collects errors and warnings while one file is parsed."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        self.errors: list[Issue] = []
        self.warnings: list[Issue] = []

    def error(self, line: int, text: str, reason: str) -> None:
        self.errors.append(Issue(self.path, line, text, reason))

    def warn(self, line: int, text: str, reason: str) -> None:
        self.warnings.append(Issue(self.path, line, text, reason))
