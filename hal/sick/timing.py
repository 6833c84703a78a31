"""Timing facts of the LMS291-S14 line (telegram listing 3.4, 4.1, 4.3, Table 10-17)."""

from __future__ import annotations

SCAN_PERIOD_S = 0.01332  # one mirror rotation; the S14 measures a whole 0.5 deg scan in one
BITS_PER_BYTE = 10  # 1 start, 8 data, 1 stop (4.1.1)
BAUDS = (9600, 19200, 38400, 500000)
POWER_ON_BAUD = 9600
# Scans the device skips after each one it sends, "0.5 deg fix (S14)" column of Table 10-17.
LOST_BETWEEN_SENT = {9600: 44, 19200: 22, 38400: 11, 500000: 0}
ACK_MAX_S = 0.060  # the device answers ACK/NAK within 60 ms (4.3)
MODE_CHANGE_MAX_S = 3.0  # a mode change may take up to 3 s (4.3)
NAK_WAIT_S = 0.030  # the host waits at least 30 ms after a NAK before sending again (4.3)
HOST_GAP_MAX_S = 0.006  # the device drops a request with a longer gap between bytes (4.3)
HOST_GAP_MIN_S = 55e-6  # minimum gap between bytes sent to the device (4.3)
DEVICE_GAP_MAX_S = 0.014  # the device may pause this long inside a telegram (4.3)


def byte_time(baud: int) -> float:
    return BITS_PER_BYTE / baud


def scan_stride(baud: int) -> int:
    """Scan-index step between two scans the device sends at this baud."""
    return LOST_BETWEEN_SENT.get(baud, 0) + 1
