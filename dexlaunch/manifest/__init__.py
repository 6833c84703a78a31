"""The YAML manifest of a session: schema, include/overlay, and checks with file:line."""

from dexlaunch.manifest.load import load_manifest
from dexlaunch.manifest.model import Computer, Manifest, ModuleSpec, Recorder, Restart
from dexlaunch.manifest.yamlloc import Loc, ManifestError, Problem

__all__ = ["Computer", "Loc", "Manifest", "ManifestError", "ModuleSpec", "Problem", "Recorder",
           "Restart", "load_manifest"]
