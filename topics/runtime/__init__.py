"""The module runtime: the base class of every DEXTER module and the process runner."""

from topics.runtime.entry import EntryError, load_entry
from topics.runtime.module import ALIVE_PREFIX, FiniteParams, Module, NoParams, alive_key

__all__ = ["ALIVE_PREFIX", "EntryError", "FiniteParams", "Module", "NoParams", "alive_key",
           "load_entry"]
