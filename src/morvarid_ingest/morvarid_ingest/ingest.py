"""``morvarid ingest FILE... --out BAG``: field NMEA logs -> a bag the graph replays.

Design notes: ``docs/design/ingest.md``, section ``morvarid_ingest.ingest``.
"""

from __future__ import annotations

import argparse
import calendar
import gc
import json
import math
import re
import struct
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from morvarid_common import contract
from morvarid_common.framing import (
    NMEA_MAX_LENGTH,
    Frame,
    LineAssembler,
    split_checksum,
    tag_block,
    tag_time,
)

from . import cdr, logfmt, scan
from .devices import SONARS, DeviceMap, DeviceMapError
from .timeline import GnssClock, Timeline

SOURCE = "field"
RAW_TOPIC = {
    "gnss": contract.GNSS_NMEA,
    "compass": contract.COMPASS_NMEA,
    "imu": contract.IMU_RAW,
    "sonar": contract.SONAR_NMEA,
    "ais": contract.FIELD_NMEA,
    "other": contract.FIELD_NMEA,
}
TIMED = {"GGA": 1, "RMC": 1, "GLL": 5, "ZDA": 1, "GNS": 1, "GST": 1}
_START = re.compile(rb"[$!\\]")
_STRING = "std_msgs/msg/String"
_CDR_HEADER = cdr.HEADER
_U32 = struct.Struct("<I")
CHUNK = 1 << 20
CHUNK_INTERVAL = 1e9  # s of log time: never (see Ingest)
GC_YOUNG = 100_000  # allocations between the cyclic GC's young collections (add_file)


@dataclass
class DeviceStats:
    sentences: int = 0
    types: Counter = field(default_factory=Counter)
    talkers: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    gaps: int = 0
    max_gap_s: float = 0.0
    backward_jumps: int = 0
    max_backward_s: float = 0.0
    time_resets: int = 0
    duplicate_epochs: int = 0
    repeated_sentences: int = 0
    over_82: int = 0
    last_t: float | None = None
    last_text: str = ""

    def as_dict(self) -> dict:
        return {
            "sentences": self.sentences,
            "types": dict(sorted(self.types.items())),
            "talkers": dict(sorted(self.talkers.items())),
            "rejected": dict(sorted(self.rejected.items())),
            "gaps": self.gaps,
            "max_gap_s": round(self.max_gap_s, 3),
            "backward_jumps": self.backward_jumps,
            "max_backward_s": round(self.max_backward_s, 3),
            "time_resets": self.time_resets,
            "duplicate_epochs": self.duplicate_epochs,
            "repeated_sentences": self.repeated_sentences,
            "over_82_chars": self.over_82,
        }


@dataclass
class Settings:
    device_map: str | None = None
    datum: str = "auto"
    gap: float = 2.0
    resync: float = 10.0
    date: str | None = None
    accept_missing_checksum: bool = False
    max_pending: int = 20000
    parse: bool = True

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class _Kind:
    """What a sentence head (``$GPGGA``) is: its device, type, topic, rules, counts.

    One per distinct head, cached, so a line costs one dict look-up, not a device
    look-up, a DeviceStats and three Counters; the counts are summed in ``summary``."""

    __slots__ = ("dev", "address", "formatter", "talker", "timed", "stats", "raw_topic",
                 "rules", "tag", "n", "ready", "driver")  # fmt: skip

    def __init__(self, dev, address, formatter, talker, timed, stats, raw_topic, rules, tag):
        self.dev, self.address, self.formatter, self.talker = dev, address, formatter, talker
        self.timed, self.stats, self.raw_topic, self.rules = timed, stats, raw_topic, rules
        self.tag = tag
        self.n = 0
        self.ready = False  # its raw topic added to the bag
        # the driver that parses it (the Reparser's device), or None
        self.driver = "sonar" if dev in SONARS else dev if dev in _DRIVERS else None


_GARBAGE = object()  # a head that is no address
_DRIVERS = ("gnss", "compass", "imu")


class Ingest:
    """One ingest run: ``add_file(path)`` for each input, then ``close()``.

    ``fast_parse``: the parsed topics through ``fastparse`` (False: the drivers'
    reference path, ``Reparser.feed_sentence``; the same bag byte for byte)."""

    def __init__(self, out, settings: Settings | None = None, progress=None, fast_parse=True):
        from morvarid_bag import bag as bagmod

        self.settings = s = settings or Settings()
        self.devmap = DeviceMap.load(s.device_map)
        self.bagmod = bagmod
        # chunks closed by size (1 MiB), not by the recorder's 1 s of log time: an MCAP
        # keeps an index entry per chunk in memory until its summary, so a day of log
        # in 1 s chunks would grow the memory (86,400 entries)
        self.writer = bagmod.BagWriter(
            out, custom_data={bagmod.SOURCE_KEY: SOURCE}, chunk_interval=CHUNK_INTERVAL
        )
        self.devices: dict[str, DeviceStats] = {}
        self.glob: Counter = Counter()
        self.inputs: list[dict] = []
        self.quirks: Counter = Counter()
        self.fixes = 0
        self.datum = None if s.datum == "auto" else tuple(float(v) for v in s.datum.split(","))
        self.progress = progress
        self.reparser = None
        if s.parse:
            from morvarid_bag.replay import Reparser

            self.reparser = Reparser()
        self.fast = None
        if self.reparser is not None and fast_parse:
            from .fastparse import FastParser

            self.fast = FastParser(self.reparser)
        self.clock = GnssClock(self._date_midnight(s.date))
        self.timeline = Timeline(None, s.gap, s.resync, s.max_pending)
        self._kinds: dict = {}
        self._known: set = set()
        self._midnights: dict = {}  # RMC date text -> its midnight (POSIX s)
        self._tod_prefix_midnight: float | None = None

    @staticmethod
    def _date_midnight(date: str | None) -> float | None:
        if not date:
            return None
        y, m, d = (int(v) for v in date.split("-"))
        return float(calendar.timegm((y, m, d, 0, 0, 0)))

    # -- devices and topics ---------------------------------------------------------
    def _dev(self, name: str) -> DeviceStats:
        st = self.devices.get(name)
        if st is None:
            st = self.devices[name] = DeviceStats()
        return st

    def _topic(self, name: str, msgtype: str) -> None:
        if not self.writer.has_topic(name):
            qos = self.bagmod.default_qos(name)
            self.writer.add_topic(name, msgtype, [qos])

    # -- input ----------------------------------------------------------------------
    def add_file(self, path) -> None:
        # the cyclic GC's young collections every 700 allocations cost about 8 % of a
        # parsed ingest (per-line tuples and lists, which die young): every GC_YOUNG
        # allocations meanwhile, then as before (the hot loop makes no cycles)
        old = gc.get_threshold()
        gc.set_threshold(max(old[0], GC_YOUNG), *old[1:])
        try:
            self._add_file(path)
        finally:
            gc.set_threshold(*old)

    def _add_file(self, path) -> None:
        path = Path(path)
        size = path.stat().st_size
        info = {"name": path.name, "bytes": size, "sha256": logfmt.sha256_file(path)}
        stream, gz = logfmt.open_log(path)
        info["gzip"] = gz
        if gz:
            self.quirks["gzip"] += 1
        if self.clock.last is None and self.clock.midnight is None:
            self.clock.midnight = self._prescan_date(path)
        splitter = logfmt.LineSplitter()
        self.assembler = LineAssembler(4096)
        lines_before = self.glob["lines"]
        done = 0
        with stream:
            raw = getattr(stream, "fileobj", None)  # gzip: progress on the compressed bytes
            while True:
                data = stream.read(CHUNK)
                if not data:
                    break
                self._lines(splitter.feed(data))
                done += len(data)
                if self.progress is not None:
                    pos = raw.tell() if raw is not None and gz else done
                    self.progress(path.name, min(pos, size), size)
            self._lines(splitter.finish())
            if getattr(stream, "error", ""):  # a cut or corrupt gzip: what it held is in
                info["gzip_error"] = stream.error
                self.quirks["bad_gzip"] += 1
        info["lines"] = self.glob["lines"] - lines_before
        info["line_endings"] = splitter.endings()
        if sum(1 for v in splitter.endings().values() if v) > 1:
            self.quirks["mixed_line_endings"] += 1
        if splitter.cut_lines:
            self.quirks["cut_overlong_lines"] += splitter.cut_lines
        self.glob["junk_bytes"] += self.assembler.junk_bytes
        if self.assembler.junk_bytes:
            self.quirks["junk_bytes"] += self.assembler.junk_bytes
        self.inputs.append(info)

    def _prescan_date(self, path) -> float | None:
        """Midnight (POSIX s) of the first RMC/ZDA date in the first 4 MiB, if any, so
        that GGA times before it have a date too."""
        stream, _ = logfmt.open_log(path)
        with stream:
            head = stream.read(4 << 20)
        for m in re.finditer(rb"[$!]..(RMC|ZDA),([^*\r\n]*)\*", head):
            f = m.group(2).decode("latin-1").split(",")
            try:
                if m.group(1) == b"RMC" and len(f) > 8 and len(f[8]) == 6:
                    d, mo, y = int(f[8][:2]), int(f[8][2:4]), int(f[8][4:6])
                    y += 1900 if y >= 80 else 2000
                elif m.group(1) == b"ZDA" and len(f) > 3 and f[3]:
                    d, mo, y = int(f[1]), int(f[2]), int(f[3])
                else:
                    continue
                return float(calendar.timegm((y, mo, d, 0, 0, 0)))
            except ValueError:
                continue
        return None

    def _lines(self, lines: list[bytes]) -> None:
        """A block of physical lines: the plain valid sentences (``scan``, most of a log)
        straight to ``_accept``, the others through ``_line``; then the bag writes."""
        slow = self._line
        kinds = self._kinds
        accept = self._accept
        n_plain = 0
        for line, k in zip(lines, scan.plain_lines(lines), strict=True):
            if k < 0:
                slow(line)
                continue
            n_plain += 1
            own = None
            if k:
                own = self._prefix(line[:k])
                line = line[k:]
            text = line.decode("ascii")
            c = text.find(",")
            head = text[:c] if c >= 0 else text[:-3]
            kind = kinds.get(head)
            if kind is None:
                kind = self._kind(head)
            if kind is _GARBAGE:
                self._reject("unknown", "garbage", text)
            else:
                accept(text, kind, c, len(text) - 3, None, own, True)
        self.glob["lines"] += n_plain
        self._drain()

    def _kind(self, head: str):
        start, address = head[0], head[1:].upper()
        if not (address.isascii() and address.isalnum() and 2 <= len(address) <= 12):
            self._kinds[head] = _GARBAGE
            return _GARBAGE
        dev = self.devmap.device(address, start)
        proprietary = address[0] == "P" and not address[1].isdigit()
        plain = len(address) == 5 and start == "$" and not proprietary
        formatter = address[2:] if plain else address
        if dev in SONARS:
            tag, raw_topic = tag_block(dev.split("_", 1)[1]), contract.SONAR_NMEA
        else:
            tag, raw_topic = "", RAW_TOPIC.get(dev)
        kind = _Kind(dev, address, formatter, address[:2] if plain else "",
                     formatter in TIMED and dev == "gnss", self._dev(dev), raw_topic,
                     self.devmap.field_rules(address), tag)  # fmt: skip
        self._kinds[head] = kind
        return kind

    def _line(self, line: bytes) -> None:
        g = self.glob
        g["lines"] += 1
        m = _START.search(line)
        if m is None:
            if line[:1] == b"#":
                self.quirks["comment_lines"] += 1
            else:
                g["lines_without_sentence"] += 1
                self.assembler.junk_bytes += len(line)
            return
        k = m.start()
        own_prefix = self._prefix(line[:k]) if k else None
        rest = line[k:]
        if rest.count(b"$") + rest.count(b"!") == 1 and b"\\" not in rest and b"\x00" not in rest:
            # one sentence on the line (the common case): no need for the assembler
            text = rest.decode("latin-1")
            if len(text) > 1:
                self._frame(Frame(text, None if len(text) <= 4096 else "too_long"), own_prefix)
            else:
                self.assembler.junk_bytes += 1
            return
        frames = self.assembler.feed(rest + b"\n")
        if len(frames) > 1:
            g["glued_lines"] += 1
            self.quirks["glued_sentences"] += len(frames) - 1
        for frame in frames:
            self._frame(frame, own_prefix)

    def _prefix(self, prefix: bytes) -> float | None:
        """The time of a line's logger prefix (None, counted, when unreadable)."""
        p = logfmt.parse_prefix(prefix)
        if p is None:
            self.assembler.junk_bytes += len(prefix)
            self.glob["unreadable_prefix"] += 1
            return None
        self.glob[f"prefix_{p[0]}"] += 1
        return self._prefix_time(p)

    def _prefix_time(self, p) -> float | None:
        kind, v = p
        if kind == "abs":
            return v
        # a time of day: on the running date (GNSS or --date), rolling over midnight
        if self._tod_prefix_midnight is None:
            mid = self.clock.midnight
            if mid is None and self.clock.last is not None:
                mid = self.clock.last - self.clock.last % 86400.0
            if mid is None:
                self.quirks["no_date"] += 1
                mid = 0.0
            self._tod_prefix_midnight = mid
            self._tod_last = v
        from morvarid_drivers.gnss import tod_difference

        d = tod_difference(v, self._tod_last)
        if d > 0 and v < self._tod_last:
            self._tod_prefix_midnight += 86400.0
        if d > 0:
            self._tod_last = v
        return self._tod_prefix_midnight + v

    def _frame(self, frame, own_prefix) -> None:
        text = frame.text
        if frame.reject is not None:  # over the assembler's 4096 characters
            self._reject("unknown", "too_long", text)
            return
        cs = split_checksum(text)
        payload = cs.payload
        comma = payload.find(",")
        head = text[0] + (payload if comma < 0 else payload[:comma])
        kind = self._kinds.get(head)
        if kind is None:
            kind = self._kind(head)
        if kind is _GARBAGE:
            self._reject("unknown", "garbage", text)
            return
        if cs.status != "ok":
            if cs.status == "missing" and self.settings.accept_missing_checksum:
                pass
            else:
                reason = {"bad": "bad_checksum", "missing": "no_checksum"}.get(
                    cs.status, "truncated"
                )
                self._reject(kind.dev, reason, text)
                return
        if not (payload.isascii() and payload.isprintable()):
            self._reject(kind.dev, "garbage", text)
            return
        c = comma + 1 if comma >= 0 else -1
        self._accept(text, kind, c, 1 + len(payload), frame.tag, own_prefix, cs.status == "ok")

    def _accept(self, text: str, kind: _Kind, c: int, star: int, tag, own, ok: bool) -> None:
        """A checked sentence (``text[c]`` its first comma, -1 if none; ``text[star]``
        the end of its payload; ``ok``: its ``*hh`` verified, not missing): counted,
        timed, queued on the time line."""
        if kind.dev == "ignore":
            kind.n += 1
            return
        dup_key = None
        if own is None and tag:
            t_tag, ok = tag_time(tag)
            self.glob["tag_blocks"] += 1
            if not ok:
                self.quirks["bad_tag_checksum"] += 1
            own = t_tag
        fields = None
        if kind.timed:
            fields = text[c + 1 : star].split(",") if c >= 0 else []
            gnss_t = self._gnss_time(kind.formatter, fields)
            if gnss_t is not None:
                dup_key = kind.address
                if own is None:
                    own = gnss_t
        st = kind.stats
        if len(text) > NMEA_MAX_LENGTH:
            st.over_82 += 1
            self.quirks["over_82_chars"] += 1
        if text == st.last_text:
            st.repeated_sentences += 1
            self.quirks["repeated_sentences"] += 1
        st.last_text = text
        kind.n += 1
        if kind.rules and fields is None:
            fields = text[c + 1 : star].split(",") if c >= 0 else []
        quirk = self.timeline.add((kind, kind.tag + text if kind.tag else text, fields, ok),
                                  own, dup_key)  # fmt: skip
        if quirk:
            self._quirk(st, quirk)

    def _quirk(self, st: DeviceStats, quirk: str) -> None:
        tl = self.timeline
        if quirk == "gap":
            st.gaps += 1
            st.max_gap_s = max(st.max_gap_s, tl.gaps[-1])
            self.quirks["gaps"] += 1
        elif quirk == "backward":
            st.backward_jumps += 1
            st.max_backward_s = max(st.max_backward_s, tl.backward[-1])
            self.quirks["time_backwards"] += 1
        elif quirk == "reset":
            st.time_resets += 1
            self.quirks["time_resets"] += 1
        elif quirk == "duplicate":
            st.duplicate_epochs += 1
            self.quirks["duplicate_epochs"] += 1

    def _gnss_time(self, formatter: str, f: list[str]) -> float | None:
        try:
            tod_s = f[TIMED[formatter] - 1] if formatter != "GLL" else f[4]
            if len(tod_s) < 6:
                return None
            tod = int(tod_s[:2]) * 3600 + int(tod_s[2:4]) * 60 + float(tod_s[4:])
            if not 0 <= tod < 86401:
                return None
            if formatter == "RMC" and len(f) > 8 and len(f[8]) == 6 and f[1] == "A":
                mid = self._midnights.get(f[8])  # the date's midnight, once per date text
                if mid is None:
                    d, mo, y = int(f[8][:2]), int(f[8][2:4]), int(f[8][4:6])
                    y += 1900 if y >= 80 else 2000
                    mid = float(calendar.timegm((y, mo, d, 0, 0, 0)))
                    if len(self._midnights) < 10000:
                        self._midnights[f[8]] = mid
                return self.clock.with_date(mid, tod)
            if formatter == "ZDA" and len(f) > 3 and f[3]:
                mid = calendar.timegm((int(f[3]), int(f[2]), int(f[1]), 0, 0, 0))
                return self.clock.with_date(float(mid), tod)
            t = self.clock.time_of_day(tod)
            if t is None:
                self.quirks["no_date"] += 1
                self.clock.midnight = 0.0
                t = self.clock.time_of_day(tod)
            return t
        except (ValueError, IndexError, OverflowError):
            return None

    def _reject(self, dev: str, reason: str, text: str) -> None:
        self._dev(dev).rejected[reason] += 1
        self.quirks[reason] += 1

    # -- output ---------------------------------------------------------------------
    def _drain(self) -> None:
        """The lines the time line has placed -> raw (and parsed) messages -> the bag."""
        placed = self.timeline.placed
        if not placed:
            return
        self.timeline.placed = []
        out: list = []
        add = out.append
        reparser, fast = self.reparser, self.fast
        known = self._known  # parsed topics already in the bag
        pack = _U32.pack
        for t, (kind, text, fields, ok) in placed:
            ns = int(round(t * 1e9))
            if not kind.ready:
                self._topic(kind.raw_topic, _STRING)
                kind.ready = True
            b = text.encode("utf-8", errors="replace")
            add((kind.raw_topic, ns, _CDR_HEADER + pack(len(b) + 1) + b + b"\x00"))
            kind.stats.last_t = t
            if reparser is None:
                continue
            dev = kind.driver
            if dev is not None and fast is not None:
                for topic, msgtype, raw, fix in fast.feed(dev, text, t, ns, ok, fields):
                    if fix is None and topic in known:
                        add((topic, ns, raw))
                    else:
                        self._write_cdr(topic, msgtype, raw, fix, ns, add)
                        known.add(topic)
            elif dev is not None:
                for topic, msg in reparser.feed_sentence(dev, text, t):
                    self._write_msg(topic, msg, ns, add)
            for rule in kind.rules:
                if rule.applies(fields):
                    for topic, msg in self._field_messages(rule, fields, t):
                        self._write_msg(topic, msg, ns, add)
        self.writer.write_many(out)

    def _write_msg(self, topic: str, msg, ns: int, add) -> None:
        fix = (
            (msg.status.status, msg.latitude, msg.longitude) if topic == contract.GNSS_FIX else None
        )
        self._write_cdr(topic, cdr._msgtype_of(msg), cdr.ros_to_cdr(msg), fix, ns, add)

    def _write_cdr(self, topic: str, msgtype: str, raw: bytes, fix, ns: int, add) -> None:
        """One parsed message (``fix``: a gnss/fix's status, latitude, longitude)."""
        if not self.writer.has_topic(topic):
            self._topic(topic, msgtype)
        add((topic, ns, raw))
        if fix is not None and fix[0] >= 0:
            self.fixes += 1
            if self.datum is None and math.isfinite(fix[1]):
                self.datum = (fix[1], fix[2])

    def _field_messages(self, rule, fields, t) -> list:
        from . import fieldmap

        return fieldmap.messages(rule, fields, t, self.reparser)

    def _merge_kinds(self) -> None:
        """The per-head counts -> each device's sentences, types and talkers."""
        for st in self.devices.values():
            st.sentences, st.types, st.talkers = 0, Counter(), Counter()
        for kind in self._kinds.values():
            if kind is _GARBAGE or not kind.n:
                continue
            st = kind.stats
            st.sentences += kind.n
            if kind.dev != "ignore":
                st.types[kind.formatter] += kind.n
                if kind.talker:
                    st.talkers[kind.talker] += kind.n

    def summary(self) -> dict:
        self._merge_kinds()
        rep = {}
        if self.reparser is not None:
            for key, core in self.reparser.cores.items():
                rej = {r.value: n for r, n in core.stats.rejected.items() if n}
                if core.stats.good_total or rej:
                    rep[key] = {"good": core.stats.good_total, "rejected": rej}
        tl = self.timeline
        quirks = Counter(self.quirks)
        for d in self.devices.values():
            quirks["multiplexed_talkers"] += len(d.talkers) > 1
            quirks["numeric_talkers"] += any(t.isdigit() for t in d.talkers)
        for dev, name in (("ais", "ais_kept_raw"), ("other", "unknown_or_proprietary_kept_raw")):
            if dev in self.devices:
                quirks[name] += self.devices[dev].sentences
        return {
            "inputs": self.inputs,
            "devices": {k: v.as_dict() for k, v in sorted(self.devices.items())},
            "lines": self.glob["lines"],
            "junk_bytes": self.glob["junk_bytes"],
            "glued_lines": self.glob["glued_lines"],
            "tag_blocks": self.glob["tag_blocks"],
            "prefixes": {k[7:]: v for k, v in self.glob.items() if k.startswith("prefix_")},
            "unreadable_prefixes": self.glob["unreadable_prefix"],
            "gaps": len(tl.gaps),
            "backward_jumps": len(tl.backward),
            "time_resets": tl.resets,
            "duplicate_epochs": tl.duplicate_epochs,
            "quirks": {k: v for k, v in sorted(quirks.items()) if v},
            "fixes": self.fixes,
            "drivers": rep,
            "datum": list(self.datum) if self.datum else None,
        }

    def close(self) -> dict:
        self.timeline.finish()
        self._drain()
        if not self.timeline.first_epoch or self.timeline.first_epoch == self.timeline.start:
            if not any(k.startswith("prefix_") for k in self.glob) and self.clock.last is None:
                self.quirks["no_time"] += 1
        summ = self.summary()
        w = self.writer
        w.set_custom_data("morvarid.ingest.inputs", json.dumps(self.inputs))
        w.set_custom_data("morvarid.ingest.settings", json.dumps(self.settings.as_dict()))
        w.set_custom_data("morvarid.ingest.summary", json.dumps(summ))
        if self.datum is not None:
            w.set_custom_data("morvarid.datum", f"{self.datum[0]:.9f},{self.datum[1]:.9f}")
        w.close()
        return summ


def format_summary(s: dict) -> str:
    out = [f"{s['lines']} lines from {len(s['inputs'])} file(s); {s['fixes']} GNSS fixes"]
    for name, d in s["devices"].items():
        rej = ", ".join(f"{k} {v}" for k, v in d["rejected"].items()) or "none"
        out.append(
            f"  {name:13s} {d['sentences']:7d} sentences  rejected: {rej}; gaps {d['gaps']}"
            f" (max {d['max_gap_s']} s), backward jumps {d['backward_jumps']}"
            f" (max {d['max_backward_s']} s), duplicate epochs {d['duplicate_epochs']},"
            f" repeated {d['repeated_sentences']}, over 82 chars {d['over_82_chars']}"
        )
        out.append("                types: " + " ".join(f"{k}:{v}" for k, v in d["types"].items()))
    q = ", ".join(f"{k} ({v})" for k, v in s["quirks"].items()) or "none"
    out.append(f"quirks: {q}")
    for key, d in s["drivers"].items():
        rej = ", ".join(f"{k} {v}" for k, v in d["rejected"].items()) or "none"
        out.append(f"  driver {key}: {d['good']} good, rejected: {rej}")
    return "\n".join(out)


class Progress:
    """A progress bar on stderr (only when it is a terminal, or forced)."""

    def __init__(self, stream=None, force: bool = False):
        self.stream = stream or sys.stderr
        self.on = force or self.stream.isatty()
        self._last = 0.0

    def __call__(self, name, done, total):
        if not self.on:
            return
        now = time.monotonic()
        if now - self._last < 0.2 and done < total:
            return
        self._last = now
        frac = done / total if total else 1.0
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r{name[:30]:30s} [{bar:30s}] {100 * frac:5.1f} %")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="morvarid ingest",
        description="Field NMEA 0183 logs (plain or gzip) -> a rosbag2 MCAP bag for replay, "
        "report and bathy; ROS 2 bags of other boats -> the contract's topics.",
    )
    ap.add_argument("files", nargs="+", metavar="FILE", help="NMEA logs (or one ROS 2 bag)")
    ap.add_argument("--out", required=True, metavar="BAG", help="bag directory to write")
    ap.add_argument("--device-map", metavar="FILE", help="YAML device map (see README)")
    ap.add_argument("--datum", default="auto", help="auto (the first fix) or LAT,LON")
    ap.add_argument("--gap", type=float, default=2.0, help="s between epochs counted a gap")
    ap.add_argument("--resync", type=float, default=10.0,
                    help="s of an earlier time base after which it is a new one")  # fmt: skip
    ap.add_argument("--date", help="YYYY-MM-DD for logs whose times carry no date")
    ap.add_argument("--accept-missing-checksum", action="store_true",
                    help="keep sentences without *hh (else rejected: no_checksum)")  # fmt: skip
    ap.add_argument("--remap", action="append", default=[], metavar="FROM:=TO",
                    help="a bag input: its topic FROM is written as the contract's TO")  # fmt: skip
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--progress", action="store_true", help="progress bar even when piped")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from morvarid_bag import bag as bagmod

    if args.datum != "auto":
        try:
            lat, lon = (float(v) for v in args.datum.split(","))
        except ValueError:
            print("error: --datum is auto or LAT,LON", file=sys.stderr)
            return 2
    for f in args.files:
        if not Path(f).exists():
            print(f"error: {f}: no such file", file=sys.stderr)
            return 2
    from . import foreign

    if any(foreign.is_bag(f) for f in args.files):
        if len(args.files) != 1:
            print("error: give one ROS 2 bag at a time", file=sys.stderr)
            return 2
        try:
            summ = foreign.convert(args.files[0], args.out, args.remap, args.datum)
        except (foreign.ForeignBagError, bagmod.BagError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(json.dumps(summ, indent=2) if args.json else foreign.format_summary(summ))
        return 0
    settings = Settings(
        device_map=args.device_map,
        datum=args.datum,
        gap=args.gap,
        resync=args.resync,
        date=args.date,
        accept_missing_checksum=args.accept_missing_checksum,
    )
    try:
        ing = Ingest(args.out, settings, Progress(force=args.progress))
    except (DeviceMapError, bagmod.BagError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for f in args.files:
        ing.add_file(f)
    summ = ing.close()
    print(json.dumps(summ, indent=2) if args.json else format_summary(summ))
    return 0
