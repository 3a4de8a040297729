"""How field logs are written: files, line ends, logger prefixes, TAG blocks.

Design notes: ``docs/design/ingest.md``, section ``morvarid_ingest.logfmt``.
"""

from __future__ import annotations

import calendar
import hashlib
import re
import zlib
from pathlib import Path

GZIP_MAGIC = b"\x1f\x8b"
MAX_LINE = 65536  # bytes: a longer physical line is cut (counted), memory stays bounded

_ISO = re.compile(
    rb"^\s*\[?(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2}):(\d{2}(?:\.\d*)?)"
    rb"\s*(Z|[+-]\d{2}:?\d{2})?\]?\s*[;,]?\s*$"
)
_CLOCK = re.compile(rb"^\s*\[?(\d{1,2}):(\d{2}):(\d{2}(?:\.\d*)?)\]?\s*[;,]?\s*$")
_EPOCH = re.compile(rb"^\s*\[?(\d{9,13}(?:\.\d*)?)\]?\s*[;,]?\s*$")


class GzipLog:
    """A gzip log read as a stream that keeps what a cut or corrupt file still holds.

    ``gzip.GzipFile.read`` raises on a file cut short (a logger killed mid-write) and
    loses the block it was decompressing; this decompresses with ``zlib`` (gzip
    members one after another, as ``cat a.gz b.gz`` makes them) and, on a cut or a bad
    block, returns what came before it and sets ``error`` (the ingest counts it)."""

    def __init__(self, f):
        self.fileobj = f
        self.error = ""
        self._z = zlib.decompressobj(wbits=31)
        self._done = False

    def read(self, size: int) -> bytes:
        out = []
        n = 0
        while n < size and not self._done:
            comp = self.fileobj.read(1 << 16)
            try:
                if not comp:
                    self._done = True
                    if not self._z.eof:
                        self.error = "gzip file cut short (no end-of-stream marker)"
                    break
                data = self._z.decompress(comp)
                while self._z.eof and self._z.unused_data:  # the next member
                    rest = self._z.unused_data
                    self._z = zlib.decompressobj(wbits=31)
                    data += self._z.decompress(rest)
            except zlib.error as exc:
                self._done = True
                self.error = f"corrupt gzip data: {exc}"
                break
            out.append(data)
            n += len(data)
        return b"".join(out)

    def close(self) -> None:
        self.fileobj.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_log(path):
    """(binary stream, is_gzip) of a log file; gzip is recognised by its magic bytes."""
    f = open(path, "rb")  # noqa: SIM115 - the caller closes it
    magic = f.read(2)
    f.seek(0)
    if magic == GZIP_MAGIC:
        return GzipLog(f), True
    return f, False


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class LineSplitter:
    """Byte chunks -> physical lines (terminators removed, empty lines dropped)."""

    def __init__(self):
        self._tail = b""
        self.crlf = self.lf = self.cr = 0
        self.cut_lines = 0
        self._prev_cr = False

    def feed(self, data: bytes) -> list[bytes]:
        n_crlf = data.count(b"\r\n") + (1 if self._prev_cr and data[:1] == b"\n" else 0)
        self.crlf += n_crlf
        self.cr += data.count(b"\r") - n_crlf + (1 if self._prev_cr and data[:1] == b"\n" else 0)
        self.lf += data.count(b"\n") - n_crlf
        self.cr -= 1 if data.endswith(b"\r") else 0  # decided with the next chunk
        self._prev_cr = data.endswith(b"\r")
        buf = self._tail + data if self._tail else data
        if b"\r" in buf:
            buf = buf.replace(b"\r", b"\n")  # CR and CRLF: empty lines are dropped below
        parts = buf.split(b"\n")
        self._tail = parts.pop()
        if len(self._tail) > MAX_LINE:
            self.cut_lines += 1
            parts.append(self._tail[:MAX_LINE])
            self._tail = b""
        return [p for p in parts if p]

    def finish(self) -> list[bytes]:
        if self._prev_cr:
            self.cr += 1
            self._prev_cr = False
        tail, self._tail = self._tail, b""
        return [tail] if tail else []

    def endings(self) -> dict:
        return {"crlf": self.crlf, "lf": self.lf, "cr": self.cr}


def _iso_seconds(m) -> float:
    y, mo, d, hh, mm = (int(m.group(i)) for i in range(1, 6))
    sec = float(m.group(6))
    t = calendar.timegm((y, mo, d, hh, mm, 0)) + sec
    tz = m.group(7)
    if tz and tz not in (b"Z",):
        sign = 1 if tz[:1] == b"+" else -1
        digits = tz[1:].replace(b":", b"")
        t -= sign * (int(digits[:2]) * 3600 + int(digits[2:4]) * 60)
    return t


def parse_prefix(prefix: bytes):
    """("abs", POSIX s) | ("tod", s of day) | None for a logger's line prefix."""
    if len(prefix) > 64:
        return None
    m = _ISO.match(prefix)
    if m:
        try:
            return "abs", _iso_seconds(m)
        except (ValueError, OverflowError):
            return None
    m = _EPOCH.match(prefix)
    if m:
        v = float(m.group(1))
        if len(m.group(1).split(b".")[0]) == 13:
            v /= 1000.0
        return "abs", v
    m = _CLOCK.match(prefix)
    if m:
        h, mi, s = int(m.group(1)), int(m.group(2)), float(m.group(3))
        if h < 24 and mi < 60 and s < 61:
            return "tod", h * 3600 + mi * 60 + s
    return None


def display_name(path) -> str:
    return Path(path).name
