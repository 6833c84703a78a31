"""Base of every bus message, and its numpy array field types (topics/messages/arrays.py).

Every message carries `stamp` (int nanoseconds, the time its data was captured, not sent) and
`source` (the module or device that produced it), per DESIGN.md "Frames and units".

`SCHEMA` and `VERSION` travel in the codec envelope: a reader refuses another schema, or a newer
major version. Minor versions only add optional fields; `extra="ignore"` lets an older reader
accept them.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import BaseModel, ConfigDict, Field

from topics.messages.arrays import array_type

ArrayU8 = array_type("uint8")
ArrayU16 = array_type("uint16")
ArrayF32 = array_type("float32")
ArrayF64 = array_type("float64")


class Message(BaseModel):
    """Common header of all bus messages."""

    model_config = ConfigDict(extra="ignore", validate_assignment=False, populate_by_name=True)

    SCHEMA: ClassVar[str] = "dex.Message"
    VERSION: ClassVar[tuple[int, int]] = (1, 0)

    stamp: int = Field(ge=0, le=2**63 - 1,
                       description="capture time of the data, integer nanoseconds (int64)")
    source: str = Field(default="", description="module or device that produced the message")
