"""Byte stream -> NMEA 0183 sentence candidates, robust to what real serial lines carry.

Design notes: ``docs/design/common.md``, section ``morvarid_common.framing``.
"""

from __future__ import annotations

import re
from typing import NamedTuple

NMEA_MAX_LENGTH = 80  # 82 characters including CR LF (NMEA 0183 v4.11, 5.3)

_TERMINATORS = re.compile(rb"[\r\n\x00]+")
_CUT = re.compile(rb"[\r\n\x00$!]")
_START = re.compile(rb"[$!]")
# A TAG block: backslash, content with no backslash or sentence start, backslash. One
# pattern for both readers: the byte stream's (a block at the end of a prefix) and the
# recorded line's (``split_tag_block``: a block at the start of a line).
_TAG = r"\\([^\\$!]*)\\"
_TAG_BLOCK = re.compile((_TAG + "$").encode())
_TAG_AT_START = re.compile(_TAG)


class Frame(NamedTuple):
    """One sentence candidate: ``text`` from its start delimiter, terminator removed.

    ``reject`` is None or ``"too_long"``; ``tag`` is the content of a TAG block that
    preceded the sentence (without the backslashes), if any.
    """

    text: str
    reject: str | None = None
    tag: str | None = None


class LineAssembler:
    """Stateful splitter of a byte stream into ``Frame`` candidates (see module doc)."""

    def __init__(self, max_length: int = NMEA_MAX_LENGTH):
        if max_length < 8:
            raise ValueError("max_length must be >= 8")
        self.max_length = int(max_length)
        self._pending = b""
        self._discard = False
        self.junk_bytes = 0
        self.bytes = 0

    def reset(self) -> None:
        """Forget a partial line (call after the port was closed and reopened)."""
        if self._pending:
            self.junk_bytes += len(self._pending)
        self._pending = b""
        self._discard = False

    def feed(self, data: bytes) -> list[Frame]:
        """Append ``data`` and return every sentence candidate completed by it."""
        self.bytes += len(data)
        buf = self._pending + data if self._pending else data
        self._pending = b""
        out: list[Frame] = []
        if self._discard:  # the rest of an over-long line: drop it
            m = _CUT.search(buf)
            if m is None:
                return out
            buf = buf[m.start() :]
            self._discard = False
        end = max(buf.rfind(b"\n"), buf.rfind(b"\r"), buf.rfind(b"\x00"))
        if end >= 0:
            for line in _TERMINATORS.split(buf[:end]):
                if line:
                    self._line(line, out)
            tail = buf[end + 1 :]
        else:
            tail = buf
        if len(tail) > self.max_length:
            k = max(tail.rfind(b"$"), tail.rfind(b"!"))
            if k > 0:  # everything before the last start delimiter is complete
                self._line(tail[:k], out)
                tail = tail[k:]
            if len(tail) > self.max_length:
                if tail[:1] in (b"$", b"!"):
                    out.append(Frame(tail.decode("latin-1"), "too_long"))
                    self._discard = True
                else:
                    self.junk_bytes += len(tail)
                tail = b""
        self._pending = tail
        return out

    def _line(self, line: bytes, out: list[Frame]) -> None:
        first = line[:1]
        if (first == b"$" or first == b"!") and line.find(b"$", 1) < 0 and line.find(b"!", 1) < 0:
            if len(line) > 1:
                self._emit(line, None, out)
            else:
                self.junk_bytes += 1
            return
        starts = [m.start() for m in _START.finditer(line)]
        if not starts:
            self.junk_bytes += len(line)
            return
        prefix = line[: starts[0]]
        tag = None
        if prefix:
            m = _TAG_BLOCK.search(prefix)
            if m is not None:
                tag = m.group(1).decode("latin-1")
                self.junk_bytes += m.start()
            else:
                self.junk_bytes += len(prefix)
        starts.append(len(line))
        for a, b in zip(starts, starts[1:], strict=False):
            piece = line[a:b]
            if len(piece) == 1:  # a lone start delimiter ("$$GPGGA")
                self.junk_bytes += 1
                continue
            if piece.endswith(b"\\"):
                # a TAG block glued after this sentence belongs to the next one
                m = _TAG_BLOCK.search(piece)
                if m is not None:
                    self._emit(piece[: m.start()], tag, out)
                    tag = m.group(1).decode("latin-1")
                    continue
            self._emit(piece, tag, out)
            tag = None

    def _emit(self, piece: bytes, tag: str | None, out: list[Frame]) -> None:
        text = piece.decode("latin-1")
        if len(text) > self.max_length:
            out.append(Frame(text, "too_long", tag))
        else:
            out.append(Frame(text, None, tag))


def nmea_checksum(payload: str) -> int:
    """8-bit XOR of the characters of ``payload`` (between the delimiter and ``*``)."""
    cs = 0
    for b in payload.encode("latin-1"):
        cs ^= b
    return cs


class ChecksumResult(NamedTuple):
    payload: str  # between the start delimiter and '*' (or the end)
    status: str  # "ok", "missing", "bad", "malformed"
    detail: str = ""


def split_checksum(text: str) -> ChecksumResult:
    """Split ``$payload*HH`` and verify HH (upper- or lower-case hex).

    ``*XX`` (what a VectorNav sends with its checksum output disabled) counts as a
    missing checksum; anything else after ``*`` that is not exactly two hex digits
    (trailing spaces allowed) is malformed.
    """
    star = text.rfind("*")
    if star < 0:
        return ChecksumResult(text[1:], "missing")
    payload = text[1:star]
    cs = text[star + 1 :].rstrip()
    if len(cs) != 2:
        return ChecksumResult(payload, "malformed", f"checksum field {cs[:8]!r}")
    if cs in ("XX", "xx"):
        return ChecksumResult(payload, "missing")
    try:
        want = int(cs, 16)
    except ValueError:
        return ChecksumResult(payload, "malformed", f"checksum field {cs!r}")
    got = nmea_checksum(payload)
    if want != got:
        return ChecksumResult(payload, "bad", f"checksum {cs} != computed {got:02X}")
    return ChecksumResult(payload, "ok")


def with_checksum(payload: str, start: str = "$") -> str:
    """``payload`` framed as a sentence with its checksum (for tests and TAG blocks)."""
    return f"{start}{payload}*{nmea_checksum(payload):02X}"


def tag_block(source: str | None = None, time: float | None = None) -> str:
    """An NMEA 4.10 TAG block: the sentence's source (``s:``) and/or its UNIX time in
    seconds (``c:``, three decimals), with its checksum: ``\\c:..,s:..*hh\\``."""
    parts = []
    if time is not None:
        parts.append(f"c:{time:.3f}")
    if source is not None:
        parts.append(f"s:{source}")
    if not parts:
        raise ValueError("a TAG block needs a source or a time")
    body = ",".join(parts)
    return f"\\{body}*{nmea_checksum(body):02X}\\"


def parse_tag_block(content: str) -> dict[str, str] | None:
    """The fields (``{"c": ..., "s": ...}``) of a TAG block's content (as ``Frame.tag``
    holds it); None when its checksum is wrong. A block without a checksum is read."""
    body, star, cs = content.partition("*")
    if star:
        try:
            if int(cs[:2], 16) != nmea_checksum(body):
                return None
        except ValueError:
            return None
    fields = {}
    for part in body.split(","):
        key, colon, value = part.partition(":")
        if colon:
            fields[key] = value
    return fields


def tag_time(content: str) -> tuple[float | None, bool]:
    """(POSIX seconds or None, checksum_ok) of a TAG block's ``c:`` field; a value over
    1e11 is milliseconds (loggers write both)."""
    fields = parse_tag_block(content)
    if fields is None:
        return None, False
    c = fields.get("c")
    if c is None:
        return None, True
    try:
        v = float(c)
    except ValueError:
        return None, True
    return (v / 1000.0 if v > 1e11 else v), True


class TagBlock(NamedTuple):
    fields: dict  # TAG code -> value (``s`` the source, ``c`` the time)
    sentence: str  # what follows the block

    @property
    def source(self) -> str | None:
        return self.fields.get("s")


def split_tag_block(text: str) -> TagBlock | None:
    """A recorded line that starts with a TAG block (``\\<code>:<value>[,...]*hh\\``,
    as ``tag_block`` writes it) -> its fields and the sentence after it; None when it
    has none, it is not closed, or its checksum is missing or wrong."""
    m = _TAG_AT_START.match(text)
    if m is None:
        return None
    content = m.group(1)
    star = content.rfind("*")
    if star < 0 or len(content) - star != 3:
        return None
    fields = parse_tag_block(content)
    return None if fields is None else TagBlock(fields, text[m.end() :])
