"""Sentence candidates -> typed NMEA sentences with pynmea2, and the field helpers.

``SentenceDecoder.decode(text)`` verifies the checksum (``framing.split_checksum``) and
returns a ``Sentence`` or raises ``Rejected`` with one of the ``Reject`` reasons that
the drivers count in their diagnostics.

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.nmea``.
"""

from __future__ import annotations

import datetime as _dt
import enum
import math

import pynmea2

from .framing import split_checksum


class Reject(enum.StrEnum):
    """Why a sentence candidate was not used (the diagnostics counter names)."""

    BAD_CHECKSUM = "bad_checksum"
    UNPARSABLE = "unparsable"
    UNSUPPORTED = "unsupported"
    TOO_LONG = "too_long"
    STALE = "stale"
    NO_CHECKSUM = "no_checksum"


class Rejected(Exception):
    """Raised by the decoder and the mappers for a sentence that must not be used."""

    def __init__(self, reason: Reject, detail: str = ""):
        super().__init__(f"{reason.value}: {detail}" if detail else reason.value)
        self.reason = reason
        self.detail = detail


class NoData(Exception):
    """A valid sentence that carries no usable value (empty fields, status V...)."""


# Sentences split by hand (no or unusable pynmea2 class), by full address.
HAND_PARSED = frozenset({"VNYMR", "PASHR"})


class Sentence:
    """A checksum-verified sentence: ``kind`` (formatter such as "GGA", or the full
    address for proprietary ones: "VNYMR", "PASHR"), ``talker`` ("" for proprietary),
    ``fields`` (raw field strings after the address) and the pynmea2 object (None for
    hand-parsed sentences)."""

    __slots__ = ("kind", "talker", "fields", "text", "msg", "checksum_ok")

    def __init__(self, kind, talker, fields, text, msg=None, checksum_ok=True):
        self.kind = kind
        self.talker = talker
        self.fields = fields
        self.text = text
        self.msg = msg
        self.checksum_ok = checksum_ok

    def get(self, name: str) -> str | None:
        """The stripped text of pynmea2 field ``name``; None when empty or absent."""
        i = self.msg.name_to_idx[name]
        if i >= len(self.fields):
            return None
        v = self.fields[i].strip()
        return v or None

    def at(self, i: int) -> str | None:
        """The stripped text of field ``i`` (0 = first after the address), or None."""
        if i >= len(self.fields):
            return None
        v = self.fields[i].strip()
        return v or None

    def __repr__(self) -> str:
        return f"Sentence({self.kind!r}, {self.talker!r}, {self.fields!r})"


class SentenceDecoder:
    """Checksum policy + pynmea2 parsing restricted to the formatters a driver uses.

    ``supported``: formatters ("GGA", "HDT"...) and hand-parsed addresses ("VNYMR").
    A sentence of another type raises ``Rejected(UNSUPPORTED)`` before pynmea2 is
    called (cheaper, and an unknown type is not an error of the stream).
    """

    def __init__(self, supported, accept_missing_checksum: bool = False):
        self.supported = frozenset(supported)
        self.accept_missing_checksum = bool(accept_missing_checksum)

    def decode(self, text: str) -> Sentence:
        cs = split_checksum(text)
        if cs.status != "ok":
            if cs.status == "bad":
                raise Rejected(Reject.BAD_CHECKSUM, cs.detail)
            if cs.status == "malformed":
                raise Rejected(Reject.UNPARSABLE, cs.detail)
            if not self.accept_missing_checksum:
                raise Rejected(Reject.NO_CHECKSUM, "sentence without checksum")
        payload = cs.payload
        if not (payload.isascii() and payload.isprintable()):
            raise Rejected(Reject.UNPARSABLE, "non-ASCII or control characters")
        comma = payload.find(",")
        address = (payload if comma < 0 else payload[:comma]).upper()
        if address in HAND_PARSED:
            if address not in self.supported:
                raise Rejected(Reject.UNSUPPORTED, address)
            fields = payload[comma + 1 :].split(",") if comma >= 0 else []
            return Sentence(address, "", fields, text, None, cs.status == "ok")
        if len(address) != 5 or not address.isalnum():
            if address[:1] == "P":
                raise Rejected(Reject.UNSUPPORTED, f"proprietary {address[:10]}")
            raise Rejected(Reject.UNPARSABLE, f"address {address[:10]!r}")
        formatter = address[2:]
        talker = address[:2]
        if formatter not in self.supported:
            raise Rejected(Reject.UNSUPPORTED, address)
        if talker[0] == "P":
            if not talker[1].isdigit():
                raise Rejected(Reject.UNSUPPORTED, f"proprietary {address}")
            payload = "XX" + payload[2:]  # see module doc: pynmea2 would read "P1GG..."
        try:
            msg = pynmea2.parse("$" + payload)
        except pynmea2.SentenceTypeError as exc:
            raise Rejected(Reject.UNSUPPORTED, str(exc)[:80]) from None
        except Exception as exc:  # ParseError and anything else pynmea2 raises
            raise Rejected(Reject.UNPARSABLE, str(exc)[:80]) from None
        if getattr(msg, "sentence_type", None) != formatter:
            raise Rejected(Reject.UNPARSABLE, f"pynmea2 read {type(msg).__name__}")
        return Sentence(formatter, talker, msg.data, text, msg, cs.status == "ok")


# ---- field helpers: None means "no data"; ValueError means garbage ------------------


def opt_float(s: str | None) -> float | None:
    """Float of a field, None when empty; ValueError for garbage, NaN or infinity."""
    if s is None:
        return None
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(f"non-finite number {s!r}")
    return v


def opt_int(s: str | None) -> int | None:
    if s is None:
        return None
    return int(s)


def latlon(dm: str | None, hemisphere: str | None, is_lat: bool) -> float | None:
    """NMEA (d)ddmm.mmmm + N/S/E/W -> signed degrees; None when either is empty."""
    if dm is None or hemisphere is None:
        return None
    h = hemisphere.upper()
    if is_lat and h not in ("N", "S") or not is_lat and h not in ("E", "W"):
        raise ValueError(f"hemisphere {hemisphere!r}")
    dot = dm.find(".")
    head = dm if dot < 0 else dm[:dot]
    if len(head) < 3 or not head.isdigit():
        raise ValueError(f"coordinate {dm!r}")
    deg = int(head[:-2])
    minutes = float(dm[len(head) - 2 :])
    if minutes >= 60.0 or deg > (90 if is_lat else 180):
        raise ValueError(f"coordinate {dm!r}")
    v = deg + minutes / 60.0
    if v > (90.0 if is_lat else 180.0):
        raise ValueError(f"coordinate {dm!r}")
    return -v if h in ("S", "W") else v


def time_of_day(s: str | None) -> float | None:
    """hhmmss[.sss] -> seconds since midnight UTC; None when empty."""
    if s is None:
        return None
    if len(s) < 6 or not s[:6].isdigit():
        raise ValueError(f"time {s!r}")
    h, m, sec = int(s[:2]), int(s[2:4]), float(s[4:])
    if h > 23 or m > 59 or not 0.0 <= sec < 61.0:  # 60.x: a leap second
        raise ValueError(f"time {s!r}")
    return h * 3600.0 + m * 60.0 + sec


def nmea_date(s: str | None) -> _dt.date | None:
    """ddmmyy -> date (years 80-99 are 19xx, as GPS receivers use); None when empty."""
    if s is None:
        return None
    if len(s) != 6 or not s.isdigit():
        raise ValueError(f"date {s!r}")
    d, m, y = int(s[:2]), int(s[2:4]), int(s[4:])
    return _dt.date(1900 + y if y >= 80 else 2000 + y, m, d)


def signed(value: float | None, direction: str | None, positive: str, negative: str):
    """A magnitude with an E/W (or similar) letter -> signed value, None when empty.

    A value without its letter is taken with its own sign (some devices write "-2.5,").
    """
    if value is None:
        return None
    if direction is None:
        return value
    d = direction.upper()
    if d == positive:
        return value
    if d == negative:
        return -value
    raise ValueError(f"direction {direction!r}")
