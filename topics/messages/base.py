"""Base of every bus message, and the numpy array field type.

Every message carries `stamp` (int nanoseconds, the time its data was captured, not sent) and
`source` (the module or device that produced it), per DESIGN.md "Frames and units".

`SCHEMA` and `VERSION` travel in the codec envelope: a reader refuses another schema, or a newer
major version. Minor versions only add optional fields; `extra="ignore"` lets an older reader
accept them.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PlainSerializer, PlainValidator, WithJsonSchema


def _array_validator(dtype: str | None):
    want = np.dtype(dtype) if dtype else None

    def validate(value: Any) -> np.ndarray:
        if isinstance(value, np.ndarray):
            # Frames are validated by header only: no copy, no pixel scan (notes/zenoh.md).
            if want is None or value.dtype == want:
                return value
            return value.astype(want)
        try:
            return np.asarray(value, dtype=want)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"cannot make a {dtype or 'numeric'} array from {type(value).__name__}") from exc

    return validate


def _array_json(value: np.ndarray) -> list[Any]:
    return value.tolist()


def array_type(dtype: str | None = None) -> Any:
    """An ndarray field of `dtype`; JSON shows it as nested lists."""
    return Annotated[
        np.ndarray,
        PlainValidator(_array_validator(dtype)),
        PlainSerializer(_array_json, when_used="json"),
        WithJsonSchema({"type": "array", "description": f"ndarray ({dtype or 'any dtype'})"}),
    ]


ArrayU8 = array_type("uint8")
ArrayU16 = array_type("uint16")
ArrayF32 = array_type("float32")
ArrayF64 = array_type("float64")


class Message(BaseModel):
    """Common header of all bus messages."""

    model_config = ConfigDict(extra="ignore", validate_assignment=False, populate_by_name=True)

    SCHEMA: ClassVar[str] = "dex.Message"
    VERSION: ClassVar[tuple[int, int]] = (1, 0)

    stamp: int = Field(ge=0, description="capture time of the data, integer nanoseconds")
    source: str = Field(default="", description="module or device that produced the message")
