"""The LMS291-S14's protocol state, as the telegram listing describes it; pure (no I/O, no clock).

Modelled (listing section in brackets): ACK then the reply; NAK on a bad CRC; silence on another
address (4.3); 20h mode switches with the installation password (6.2, 7.4.1), baud changes
(group D) taking effect after the A0h reply, streaming of ranges + reflectivity (20h 50h) and
stop (20h 25h); 31h status B1h (7.6); 3Ah type BAh (7.15); 74h configuration F4h (7.43); 77h
configuration F7h, installation mode only, counted as an EEPROM write (7.46); 44h one C4h scan
(7.24); 10h reset: 91h, then 90h, back to 9600 Bd (7.3); 3Bh and anything else unknown or out
of place get 92h (7.16.1: 3Bh is not valid on the S14).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field, replace

import numpy as np

from hal.sick import commands as cmd
from hal.sick import replies as rep
from hal.sick.config import SIZE as CONFIG_SIZE
from hal.sick.config import LmsConfig
from hal.sick.status import LmsStatus
from hal.sick.telegram import ACK, DEFAULT_STATUS, NAK, REPLY_BIT, Telegram, reply
from hal.sick.timing import POWER_ON_BAUD

TYPE_STRING = "LMS291;S14;X01.27 "
FIRMWARE = "X01.27 "


@dataclass(frozen=True, slots=True)
class Timing:
    """Device reaction times. The listing allows up to 60 ms for ACK/NAK and up to 3 s for a
    mode change (4.3); the defaults are short so tests stay fast."""

    ack_s: float = 0.001
    reply_s: float = 0.005
    mode_change_s: float = 0.03
    eeprom_write_s: float = 0.08
    reset_s: float = 0.3


@dataclass(frozen=True, slots=True)
class Send:
    """Bytes to put on the line once `delay_s` has passed since the request."""

    data: bytes
    delay_s: float


@dataclass(frozen=True, slots=True)
class Reaction:
    """What the device does about one request: bytes to send, then state changes that take
    effect once the last of them is on the line."""

    sends: tuple[Send, ...] = ()
    new_baud: int | None = None
    stream: bool | None = None  # True: start streaming after the reply; False: stop now
    single_scan: tuple[int, int] | None = None  # 44h: send one C4h with this sub-range


@dataclass
class LmsDevice:
    address: int = 0
    password: bytes = cmd.DEFAULT_PASSWORD
    config: LmsConfig = field(default_factory=LmsConfig)  # the EEPROM: kept while we live
    timing: Timing = field(default_factory=Timing)
    baud: int = POWER_ON_BAUD
    operating_mode: int = cmd.MODE_ON_REQUEST
    reflectivity_range: tuple[int, int] = (1, 181)
    eeprom_writes: int = 0
    telegram_index: int = 0
    rejected: int = 0

    @property
    def streaming(self) -> bool:
        return self.operating_mode == cmd.MODE_STREAM_RANGE_REFLECTIVITY

    def _reply(self, code: int, data: bytes = b"") -> bytes:
        return reply(code, data, DEFAULT_STATUS, REPLY_BIT | self.address)

    def _for_me(self, address: int) -> bool:
        return address in (0, self.address)

    def on_bad_frame(self, address: int) -> Reaction:
        """A frame whose CRC failed: NAK if it was addressed to us, else silence."""
        if not self._for_me(address):
            return Reaction()
        return Reaction((Send(bytes([NAK]), self.timing.ack_s),))

    def status(self) -> LmsStatus:
        return LmsStatus(software_version=FIRMWARE, operating_mode=self.operating_mode,
                         measuring_mode=self.config.measuring_mode, baud=self.baud,
                         address=self.address, unit=self.config.unit)

    def on_request(self, tel: Telegram) -> Reaction:
        if not self._for_me(tel.address):
            return Reaction()
        ack = Send(bytes([ACK]), self.timing.ack_s)
        handler = {
            cmd.SWITCH_MODE: self._switch_mode, cmd.REQUEST_STATUS: self._status,
            cmd.REQUEST_TYPE: self._type, cmd.REQUEST_CONFIG: self._config,
            cmd.CONFIGURE: self._configure, cmd.RESET: self._reset,
            cmd.REQUEST_RANGE_REFLECTIVITY: self._one_scan,
        }.get(tel.command)
        reaction = handler(tel.data) if handler else None
        if reaction is None:
            self.rejected += 1
            reaction = Reaction((Send(self._reply(rep.REJECTED), self.timing.reply_s),))
        return replace(reaction, sends=(ack, *reaction.sends))

    def _mode_reply(self, ok: bool) -> Send:
        return Send(self._reply(rep.MODE_SWITCHED, bytes([0 if ok else 1])),
                    self.timing.mode_change_s)

    def _switch_mode(self, data: bytes) -> Reaction | None:
        if not data:
            return None
        sub, args = data[0], data[1:]
        if sub == cmd.MODE_INSTALLATION:
            ok = args[:8] == self.password and len(args) == 8
            if ok:
                self.operating_mode = cmd.MODE_INSTALLATION
            return Reaction((self._mode_reply(ok),), stream=False if ok else None)
        if sub == cmd.MODE_TEST_PASSWORD:
            return Reaction((self._mode_reply(args == self.password),))
        if sub in cmd.BAUD_OF_SUBCOMMAND:
            return Reaction((self._mode_reply(True),), new_baud=cmd.BAUD_OF_SUBCOMMAND[sub])
        if sub in (cmd.MODE_ON_REQUEST, cmd.MODE_DIAGNOSIS):
            self.operating_mode = sub
            return Reaction((self._mode_reply(True),), stream=False)
        if sub == cmd.MODE_STREAM_RANGE_REFLECTIVITY:
            if len(args) != 4:
                return None
            first, last = struct.unpack("<HH", args)
            if not 1 <= first <= last <= cmd.BEAMS:
                return None
            self.reflectivity_range = (first, last)
            self.operating_mode = sub
            return Reaction((self._mode_reply(True),), stream=True)
        return None

    def _status(self, data: bytes) -> Reaction:
        return Reaction((Send(self._reply(rep.STATUS, self.status().encode()),
                              self.timing.reply_s),))

    def _type(self, data: bytes) -> Reaction:
        return Reaction((Send(self._reply(rep.TYPE, TYPE_STRING.encode("ascii")),
                              self.timing.reply_s),))

    def _config(self, data: bytes) -> Reaction:
        return Reaction((Send(self._reply(rep.CONFIG, self.config.encode()),
                              self.timing.reply_s),))

    def _configure(self, data: bytes) -> Reaction | None:
        if self.operating_mode != cmd.MODE_INSTALLATION:
            return None
        if len(data) != CONFIG_SIZE:
            return None
        new = LmsConfig.decode(data)
        try:
            new.coding  # noqa: B018 - validates measuring mode and unit
        except ValueError:
            return Reaction((Send(self._reply(rep.CONFIGURED, b"\x00" + self.config.encode()),
                                  self.timing.eeprom_write_s),))
        self.config = new
        self.eeprom_writes += 1
        return Reaction((Send(self._reply(rep.CONFIGURED, b"\x01" + new.encode()),
                              self.timing.eeprom_write_s),))

    def _one_scan(self, data: bytes) -> Reaction | None:
        if len(data) != 4:
            return None
        first, last = struct.unpack("<HH", data)
        if not 1 <= first <= last <= cmd.BEAMS:
            return None
        return Reaction(single_scan=(first, last))

    def power_on_message(self) -> bytes:
        """90h, sent once after power-on (7.3.2)."""
        return self._reply(rep.POWER_ON, TYPE_STRING.encode("ascii"))

    def _reset(self, data: bytes) -> Reaction:
        self.operating_mode = cmd.MODE_ON_REQUEST
        power_on = self.power_on_message()
        return Reaction((Send(self._reply(rep.RESET_CONFIRMED), 0.01),
                         Send(power_on, self.timing.reset_s)),
                        new_baud=POWER_ON_BAUD, stream=False)

    def scan_telegram(self, scan_index: int, ranges_m: np.ndarray, reflectivity: np.ndarray,
                      sub_range: tuple[int, int] | None = None) -> bytes:
        """One C4h telegram: of the stream, or of a 44h request with its own sub-range."""
        first, last = sub_range or self.reflectivity_range
        indices = (scan_index, self.telegram_index) if self.config.realtime_indices else None
        self.telegram_index = (self.telegram_index + 1) & 0xFF
        data = rep.encode_range_reflectivity(ranges_m, reflectivity, self.config.coding,
                                             first, last, indices)
        return self._reply(rep.RANGE_REFLECTIVITY, data)
