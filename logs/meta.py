"""What every log file says about where it came from (thesis 5.1): manifest, version, computer."""

from __future__ import annotations

import json
import socket
import subprocess
from functools import cache, lru_cache
from importlib import metadata
from pathlib import Path

from topics.messages import BY_SCHEMA

REPO = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def package_version() -> str:
    try:
        return metadata.version("dexter-lanes")
    except metadata.PackageNotFoundError:
        return "unknown"


@lru_cache(maxsize=1)
def git_revision() -> str:
    """HEAD of the source tree, with `+dirty` when it has local changes; "" outside git."""
    try:
        rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "-uno"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return rev + ("+dirty" if dirty else "")


def computer_name(given: str = "") -> str:
    return given or socket.gethostname()


def file_metadata(computer: str, batch: str, manifest_path: str = "") -> dict[str, str]:
    """The `dexter` metadata record of a log file."""
    manifest = ""
    if manifest_path:
        try:
            manifest = Path(manifest_path).read_text()
        except OSError as exc:
            manifest = f"(could not read {manifest_path}: {exc.strerror})"
    return {
        "computer": computer, "batch": batch, "package_version": package_version(),
        "git_revision": git_revision(), "manifest_path": manifest_path, "manifest": manifest,
    }


@cache
def schema_json(schema_name: str) -> bytes:
    """The pydantic JSON schema of a message schema name; b"" for one we do not know."""
    model = BY_SCHEMA.get(schema_name)
    if model is None:
        return b""
    return json.dumps(model.model_json_schema(), sort_keys=True).encode()
