"""Pure conversion of IIDC frame buffers to bus images (numpy in, numpy out).

IIDC YUV 4:2:2 is U Y0 V Y1 (UYVY) unless the frame says YUYV; both go on the bus as they are
(PixelEncoding.UYVY / YUYV, 2 bytes a pixel). YUV 4:1:1 (U Y0 Y1 V Y2 Y3) is widened to UYVY
by repeating each chroma sample for two pixel pairs, so consumers see one 4:2:2 format. RGB8
becomes BGR and MONO8 stays mono. Rows may be padded: `stride` is the bytes per row.
"""

from __future__ import annotations

import numpy as np

from hal.camera.iidc import modes as m
from topics.messages import PixelEncoding


class UnpackError(ValueError):
    pass


_BYTES_PER_PIXEL = {m.YUV422: 2.0, m.YUV411: 1.5, m.MONO8: 1.0, m.RGB8: 3.0}


def encoding_of(coding: int, byte_order: int = m.BYTE_ORDER_UYVY) -> PixelEncoding:
    """The bus encoding frames of `coding` are put in (YUV 4:1:1 is widened to UYVY)."""
    if coding == m.YUV422:
        return PixelEncoding.YUYV if byte_order == m.BYTE_ORDER_YUYV else PixelEncoding.UYVY
    if coding == m.YUV411:
        return PixelEncoding.UYVY
    if coding == m.MONO8:
        return PixelEncoding.MONO8
    if coding == m.RGB8:
        return PixelEncoding.BGR8
    name = m.CODING_NAMES.get(coding, str(coding))
    ok = ", ".join(m.CODING_NAMES[c] for c in m.SUPPORTED_CODINGS)
    raise UnpackError(f"colour coding {name} is not supported; use a mode with {ok}")


def _rows(buf: bytes | memoryview | np.ndarray, height: int, row_bytes: int, stride: int) -> np.ndarray:
    flat = np.frombuffer(buf, dtype=np.uint8)
    stride = stride or row_bytes
    if stride < row_bytes:
        raise UnpackError(f"stride {stride} is less than a row of {row_bytes} bytes")
    if flat.size < stride * (height - 1) + row_bytes:
        raise UnpackError(f"buffer of {flat.size} bytes is short of {height} rows of {row_bytes} (stride {stride})")
    if flat.size < stride * height:
        flat = np.concatenate([flat, np.zeros(stride * height - flat.size, np.uint8)])
    return flat[: stride * height].reshape(height, stride)[:, :row_bytes]


def unpack(
    buf: bytes | memoryview | np.ndarray, width: int, height: int, coding: int, stride: int = 0,
    byte_order: int = m.BYTE_ORDER_UYVY,
) -> tuple[np.ndarray, PixelEncoding]:
    """(image, encoding) of one frame; the image owns its memory (the DMA buffer goes back)."""
    enc = encoding_of(coding, byte_order)
    if width <= 0 or height <= 0:
        raise UnpackError(f"bad frame size {width}x{height}")
    row_bytes = int(width * _BYTES_PER_PIXEL[coding])
    rows = _rows(buf, height, row_bytes, stride)
    if coding == m.YUV422:
        return rows.reshape(height, width, 2).copy(), enc
    if coding == m.MONO8:
        return rows.copy(), enc
    if coding == m.RGB8:
        return np.ascontiguousarray(rows.reshape(height, width, 3)[:, :, ::-1]), enc
    return _yuv411_to_uyvy(rows, width, height), enc


def _yuv411_to_uyvy(rows: np.ndarray, width: int, height: int) -> np.ndarray:
    if width % 4:
        raise UnpackError(f"YUV 4:1:1 needs a width that is a multiple of 4, got {width}")
    g = rows.reshape(height, width // 4, 6)  # U Y0 Y1 V Y2 Y3
    out = np.empty((height, width // 4, 8), np.uint8)  # U Y0 V Y1 U Y2 V Y3
    out[..., 0] = out[..., 4] = g[..., 0]
    out[..., 2] = out[..., 6] = g[..., 3]
    out[..., 1], out[..., 3], out[..., 5], out[..., 7] = g[..., 1], g[..., 2], g[..., 4], g[..., 5]
    return out.reshape(height, width, 2)
