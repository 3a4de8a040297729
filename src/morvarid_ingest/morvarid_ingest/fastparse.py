"""The ingest's parsed topics at speed: the drivers' own mappers, fed without pynmea2's
regex, their outputs packed straight to CDR; the same bytes as the reference path.

Reference: ``Reparser.feed_sentence`` (the drivers' ``SentenceDecoder``: checksum and
pynmea2; the mappers; ``ros_convert``'s ROS messages) then ``cdr.ros_to_cdr``. Here
``FastDecoder`` gives the decoder's ``Sentence`` for a plain sentence of a supported type
(fields = pynmea2's ``data``; a pynmea2 object of the same class, built without the
regex) and hands anything else to the decoder; the mappers and ``DriverCore.handle``
(counts, rejections) run unchanged; ``FastParser.feed`` packs each output with one
precompiled struct per message type and frame, and sends what it does not cover through
``ros_convert`` + ``cdr.ros_to_cdr``; held to the reference byte for byte by
test_ingest_fastparse. Design notes: ``docs/design/ingest.md`` (``fastparse``).
"""

from __future__ import annotations

import math
import operator
import struct

import pynmea2
from morvarid_common import contract
from morvarid_common.framing import NMEA_MAX_LENGTH, nmea_checksum, split_tag_block
from morvarid_common.timeutil import sec_to_stamp_fields
from morvarid_drivers.compass import Heading, heading_to_yaw
from morvarid_drivers.core import UNKNOWN_VARIANCE
from morvarid_drivers.gnss import GnssFix, GnssTime, GnssVelocity, velocity_covariance
from morvarid_drivers.imu import ImuSample, quaternion_from_euler
from morvarid_drivers.nmea import HAND_PARSED, NoData, Reject, Rejected, Sentence
from morvarid_drivers.sonar import Depth, WaterTemperature

from morvarid_drivers import nmea

from . import cdr

_HEX = frozenset("0123456789abcdefABCDEF")
_TALKER_CLASSES = pynmea2.TalkerSentence.sentence_types
_NAN = float("nan")
_U = UNKNOWN_VARIANCE
_UNMEASURED = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_F32_MAX = 3.402823466e38  # the ROS message classes' float32 bound (else they raise)
_I32 = (-(2**31), 2**31 - 1)


class _Hint:
    """Set by the caller for the next ``decode``: its sentence's checksum is verified."""

    __slots__ = ("checked",)

    def __init__(self):
        self.checked = False


class FastDecoder:
    """``SentenceDecoder.decode`` (``ref``) for ``$TTFFF,...*hh`` of a supported type
    (and ``Rejected(UNSUPPORTED)`` for one of another type), the same ``Sentence``;
    every other text goes to ``ref.decode``."""

    def __init__(self, ref, hint: _Hint, counts: dict):
        self.ref = ref
        self.counts = counts
        self.supported = ref.supported
        self.accept_missing_checksum = ref.accept_missing_checksum
        self.hint = hint
        self.classes = {f: _TALKER_CLASSES[f] for f in ref.supported if f in _TALKER_CLASSES}

    def decode(self, text: str) -> Sentence:
        checked, self.hint.checked = self.hint.checked, False
        self.counts["fast"] += 1  # undone below when the reference decodes it
        s = self._decode(text, checked)
        if s is None:
            self.counts["fast"] -= 1
            self.counts["reference"] += 1
            return self.ref.decode(text)
        return s

    def _decode(self, text: str, checked: bool) -> Sentence | None:
        """The Sentence, or None for the reference decoder (raises as it would)."""
        n = len(text)
        star = n - 3
        if n < 10 or text[0] != "$" or text[star] != "*":
            return None
        payload = text[1:star]
        if payload.find(",") != 5 or "*" in payload:
            return None
        if not (payload.isascii() and payload.isprintable()):
            return None
        if not checked:
            h, lo = text[n - 2], text[n - 1]
            if h not in _HEX or lo not in _HEX or int(h + lo, 16) != nmea_checksum(payload):
                return None
        address = payload[:5].upper()
        if not address.isalnum():
            return None
        if address in HAND_PARSED:
            if address not in self.supported:
                raise Rejected(Reject.UNSUPPORTED, address)
            return Sentence(address, "", payload[6:].split(","), text, None, True)
        formatter = address[2:]
        if formatter not in self.supported:
            raise Rejected(Reject.UNSUPPORTED, address)
        cls = self.classes.get(formatter)
        if cls is None or address[0] == "P":
            return None
        data = payload[6:].split(",")
        msg = object.__new__(cls)  # what pynmea2.parse returns, without its regex
        d = msg.__dict__
        d["talker"], d["sentence_type"], d["data"] = address[:2], formatter, data
        return Sentence(formatter, address[:2], data, text, msg, True)


class _Layout:
    """A CDR struct format: a header (stamp, constant frame_id), then fields, each
    aligned to its size from the start of the payload after the encapsulation."""

    def __init__(self, frame_id: str):
        self.fmt, self.o = "<4s", 0  # the encapsulation header, then the payload
        self.add("i")
        self.add("I")
        self.frame = self.string(frame_id)

    def add(self, code: str, align: int | None = None) -> None:
        size = struct.calcsize("<" + code)
        pad = -self.o % (align or size)
        self.fmt += "x" * pad + code
        self.o += pad + size

    def string(self, text: str) -> bytes:
        b = text.encode("utf-8")
        value = struct.pack("<I", len(b) + 1) + b + b"\x00"
        self.add(f"{len(value)}s", 4)
        return value

    def struct(self) -> struct.Struct:
        return struct.Struct(self.fmt)


def _stripped(fields: list, n: int) -> list:
    """The first ``n`` fields as ``Sentence.get`` gives them: stripped, None when empty
    or absent."""
    g = [v.strip() or None for v in fields[:n]]
    return g + [None] * (n - len(g))


def _packer_of(values, *fields: str):
    """A packer ``(output, sec, nsec)`` calling ``values(*output's fields, sec, nsec)``;
    ``values`` kept on it for the fused handlers (they pack without the output object)."""
    get = operator.attrgetter(*fields)

    def packer(o, sec: int, nsec: int):
        return values(*get(o), sec, nsec)

    packer.values = values
    return packer


def _f32_ok(v: float) -> bool:
    return not (v < -_F32_MAX or v > _F32_MAX) or math.isinf(v)


class FastParser:
    """``feed(device, text, t, checked)`` -> ``[(topic, msgtype, cdr, fix)]``, what
    ``Reparser.feed_sentence`` + ``cdr.ros_to_cdr`` give (``fix``: (status, latitude,
    longitude) of a gnss/fix, else None). ``checked``: the caller verified the
    sentence's ``*hh``. Installs a ``FastDecoder`` on each of the reparser's cores."""

    def __init__(self, reparser):
        self.rp = reparser
        self.hint = _Hint()
        # sentences parsed in one step (``_fused``), decoded fast, by the reference decoder
        self.counts = {"fast": 0, "reference": 0}
        self.fused = 0
        self._routes: dict = {}  # a sonar line's TAG block -> its core key
        self._lanes: dict = {}  # core key -> (core, {"$GPGGA,": fused handler or None})
        for core in reparser.cores.values():
            core.decoder = FastDecoder(core.decoder, self.hint, self.counts)
        self._packers: dict = {}
        self._dates: dict = {}
        self._vel_cov: dict = {}

    def feed(self, device: str, text: str, t: float, ns: int, checked: bool, fields=None) -> list:
        """``ns``: ``t`` in integer nanoseconds (``round(t * 1e9)``, the bag's log time);
        ``checked``: the caller verified the sentence's ``*hh`` and that its payload is
        printable ASCII (the ingest's checks); ``fields``: the payload's fields after the
        address when the caller has them."""
        sec, nsec = divmod(ns, 1_000_000_000)
        stamp_ok = _I32[0] <= sec <= _I32[1]
        if checked and stamp_ok:
            res = self._fused(device, text, t, sec, nsec, fields)
            if res is not None:
                self.fused += 1
                return res
        self.hint.checked = checked
        key, outputs = self.rp.sentence_outputs(device, text, t)
        self.hint.checked = False
        if not outputs:
            return outputs
        res = self._packed(key, outputs, sec, nsec) if stamp_ok else None
        if res is None:
            res = [r for o in outputs for r in self._reference_messages(key, o, t)]
        return res

    # -- one step for the common sentences: the mappers' own code from their values on --
    def _fused(self, device: str, text: str, t: float, sec: int, nsec: int, fields):
        """The outputs of a checksum-verified plain sentence of a common type, read and
        mapped in one step (the mapper's state and the core's counts as the reference
        leaves them); None, before any change, for the reference path."""
        key = device
        if device == "sonar":
            end = text.find("\\", 1) if text[:1] == "\\" else -1
            if end < 0:
                return None
            key = self._routes.get(text[: end + 1])
            if key is None:
                tag = split_tag_block(text)
                if tag is None or f"sonar:{tag.source}" not in self.rp.cores:
                    return None
                key = self._routes[text[: end + 1]] = f"sonar:{tag.source}"
            text = text[end + 1 :]
        lane = self._lanes.get(key)
        if lane is None:
            lane = self._lanes[key] = (self.rp.cores[key], {})
        core, heads = lane
        head = text[:7]  # "$GPGGA,"
        handler = heads.get(head, False)
        if handler is False:
            handler = heads[head] = self._handler(core, head)
        n = len(text)  # (a text shorter than 10 has no "*" at n - 3: the head is there)
        if handler is None or n > core.assembler.max_length or text[n - 3] != "*":
            return None
        if text.find("*", 7, n - 3) >= 0:  # (its payload is printable ASCII: ``feed``)
            return None
        if core.stats.first_t is None:
            core.stats.first_t = t
        if fields is None:  # (the ingest's fields are those of the sentence itself)
            fields = text[7 : n - 3].split(",")
        return handler(key, core, text, fields, t, sec, nsec)

    def _handler(self, core, head: str):
        address = head[1:6]
        if len(head) < 7 or head[0] != "$" or head[6] != ",":
            return None
        if not (address.isalnum() and address.isupper()) or address[0] == "P":
            return None
        if address in HAND_PARSED:
            return None
        formatter = address[2:]
        if formatter not in core.decoder.supported:
            return self._unsupported
        return {"GGA": self._gga, "RMC": self._rmc, "GSA": self._gsa, "HDT": self._hdt,
                "DPT": self._dpt}.get(formatter)  # fmt: skip

    @staticmethod
    def _count(core, kind: str, text: str, t: float, has_data: bool) -> None:
        """What ``DriverCore.handle`` counts for a sentence its mapper took."""
        core.stats.sentence(kind, t, has_data)
        if len(text) > NMEA_MAX_LENGTH:
            core.stats.long_sentences += 1

    @staticmethod
    def _failed(core, kind: str, text: str, t: float, exc: Exception) -> list:
        """``DriverCore.handle``'s accounting of a mapper's exception."""
        stats = core.stats
        if isinstance(exc, Rejected):
            stats.reject(exc.reason, exc.detail, text, t)
        elif isinstance(exc, NoData):
            stats.sentence(kind, t, has_data=False)
            stats.last_error = f"no data in {kind}: {exc}"
            stats.last_error_t = t
        else:
            stats.reject(Reject.UNPARSABLE, f"{kind}: {type(exc).__name__}: {exc}", text, t)
        return []

    def _unsupported(self, key, core, text, f, t, sec, nsec) -> list:
        core.stats.reject(Reject.UNSUPPORTED, text[1:6], text, t)
        return []

    def _packed(self, key: str, outputs: list, sec: int, nsec: int) -> list | None:
        """The outputs' messages packed, or None when one is not covered (then all go
        through the reference conversion)."""
        packers = self._packers.get(key)
        if packers is None:
            packers = self._packers[key] = self._make_packers(key.split(":", 1)[0], key)
        res = []
        for o in outputs:
            p = packers.get(type(o))
            r = p(o, sec, nsec) if p is not None else None
            if r is None:
                return None
            res.append(r)
        return res

    def _gga(self, key, core, text, f, t, sec, nsec):
        g = _stripped(f, 11)
        try:  # GnssMapper._gga's reading of the fields
            tod = nmea.time_of_day(g[0])
            lat, lon = nmea.latlon(g[1], g[2], True), nmea.latlon(g[3], g[4], False)
            quality, nsat = nmea.opt_int(g[5]), nmea.opt_int(g[6])
            hdop, alt, sep = nmea.opt_float(g[7]), nmea.opt_float(g[8]), nmea.opt_float(g[10])
        except Exception:
            return None
        if hdop is not None and hdop < 0:
            return None
        try:
            out = core.mapper.gga_values(text[1:3], text, tod, lat, lon, quality, nsat, hdop,
                                         alt, sep, t)  # fmt: skip
        except Exception as exc:
            return self._failed(core, "GGA", text, t, exc)
        return self._finish(key, core, "GGA", text, out, t, sec, nsec)

    def _finish(self, key, core, kind, text, out, t, sec, nsec):
        res = self._packed(key, out, sec, nsec)
        if res is None:
            res = [r for o in out for r in self._reference_messages(key, o, t)]
        has_data = True
        for o in out:
            has_data = o.has_data
            if has_data:
                break
        self._count(core, kind, text, t, has_data)
        return res

    def _rmc(self, key, core, text, f, t, sec, nsec):
        g = _stripped(f, 12)
        try:  # GnssMapper._rmc's reading of the fields
            tod = nmea.time_of_day(g[0])
            date = self._dates.get(g[8])  # a date object is immutable: one per text
            if date is None:
                date = nmea.nmea_date(g[8])
                if len(self._dates) < 10000:
                    self._dates[g[8]] = date
            status, mode = (g[1] or "").upper(), (g[11] or "").upper()
            sog, cog = nmea.opt_float(g[6]), nmea.opt_float(g[7])
            lat, lon = nmea.latlon(g[2], g[3], True), nmea.latlon(g[4], g[5], False)
        except Exception:
            return None
        if status != "A" or mode == "N":
            return None
        m = core.mapper
        try:
            m.history.check("RMC", tod, text)
            out = m.rmc_values(text[1:3], tod, date, mode, sog, cog, lat, lon, t)
        except Exception as exc:
            return self._failed(core, "RMC", text, t, exc)
        return self._finish(key, core, "RMC", text, out, t, sec, nsec)

    def _gsa(self, key, core, text, f, t, sec, nsec):
        h = f[15].strip() if len(f) > 15 else ""
        if not h:
            return None
        try:
            hdop = nmea.opt_float(h)
        except Exception:
            return None
        core.mapper._gsa_hdop = (hdop, t)  # GnssMapper._gsa
        self._count(core, "GSA", text, t, True)
        return []

    def _hdt(self, key, core, text, f, t, sec, nsec):
        h = f[0].strip()
        if not h:
            return None
        try:
            heading = nmea.opt_float(h)
        except Exception:
            return None
        if not 0.0 <= heading <= 360.0:
            return None
        m = core.mapper  # CompassMapper.handle for HDT
        cfg = m.cfg
        if not m.pref.use("HDT", t):
            self._count(core, "HDT", text, t, True)
            return []
        rate = rate_var = None
        if m._rot is not None and 0.0 <= t - m._rot[1] <= cfg.rot_max_age:
            rate = m._rot[0]
            rate_var = math.radians(cfg.rot_sigma_deg_s) ** 2
        packers = self._packers.get(key)
        if packers is None:
            packers = self._packers[key] = self._make_packers("compass", key)
        # the Heading(heading_to_yaw(true), radians(sigma) ** 2, rate, rate_var, ...) packed
        r = packers[Heading].values(heading_to_yaw(heading),
                                    math.radians(cfg.heading_sigma_deg) ** 2, rate, rate_var,
                                    sec, nsec)  # fmt: skip
        self._count(core, "HDT", text, t, True)
        return [r]

    def _dpt(self, key, core, text, f, t, sec, nsec):
        d = f[0].strip()
        o = f[1].strip() if len(f) > 1 else ""
        if not d:
            return None
        try:
            depth, dpt_offset = nmea.opt_float(d), nmea.opt_float(o or None)
        except Exception:
            return None
        m = core.mapper  # SonarMapper.handle for DPT
        offset = m.offset
        if m.cfg.use_dpt_offset and dpt_offset is not None:
            offset = dpt_offset
        if depth < 0:
            return None
        if not m.pref.use("DPT", t):
            self._count(core, "DPT", text, t, True)
            return []
        packers = self._packers.get(key)
        if packers is None:
            packers = self._packers[key] = self._make_packers("sonar", key)
        p = packers[Depth]
        r = p.values(m.name, depth + offset, sec, nsec) if p is not None else None
        if r is None:  # (Depth(name, depth + offset, depth, offset, "DPT") not packed)
            out = [Depth(m.name, depth + offset, depth, offset, "DPT")]
            return self._finish(key, core, "DPT", text, out, t, sec, nsec)
        self._count(core, "DPT", text, t, True)
        return [r]

    def _reference_messages(self, key: str, o, t: float) -> list:
        res = []
        for topic, msg in self.rp._convert(key.split(":", 1)[0], key, o, t):
            fix = None
            if topic == contract.GNSS_FIX:
                fix = (msg.status.status, msg.latitude, msg.longitude)
            res.append((topic, cdr._msgtype_of(msg), cdr.ros_to_cdr(msg), fix))
        return res

    def _make_packers(self, device: str, key: str) -> dict:
        rp = self.rp
        c = rp.cfg[device]
        frame_id = rp.sonar_frames[key.split(":", 1)[1]] if device == "sonar" else c.frame_id
        if device == "gnss":
            return {GnssFix: self._navsatfix(frame_id), GnssVelocity: self._twist(frame_id),
                    GnssTime: self._time_reference(c.time_ref_source)}  # fmt: skip
        if device == "compass":
            return {Heading: self._heading(frame_id)}
        if device == "imu":
            return {ImuSample: self._imu(frame_id)}
        if device == "sonar":
            return {Depth: self._range(frame_id, c), WaterTemperature: self._temperature(frame_id)}
        return {}

    # -- one packer per output type: (output, t) -> (topic, msgtype, cdr, fix) or None --
    def _navsatfix(self, frame_id: str):
        lay = _Layout(frame_id)
        for code, align in (("b", 1), ("H", 2), ("12d", 8), ("B", 1)):
            lay.add(code, align)
        pack, head = lay.struct().pack, lay.frame

        def packer(f: GnssFix, sec: int, nsec: int):
            lat = _NAN if f.latitude is None else float(f.latitude)
            lon = _NAN if f.longitude is None else float(f.longitude)
            alt = _NAN if f.altitude is None else float(f.altitude)
            raw = pack(cdr.HEADER, sec, nsec, head, f.status, f.service, lat, lon, alt, *f.covariance,
                       f.covariance_type)  # fmt: skip
            return (contract.GNSS_FIX, "sensor_msgs/msg/NavSatFix", raw,
                    (f.status, lat, lon))  # fmt: skip

        return packer

    def _twist(self, frame_id: str):
        lay = _Layout(frame_id)
        lay.add("42d", 8)
        pack, head = lay.struct().pack, lay.frame
        covs = self._vel_cov

        def packer(v: GnssVelocity, sec: int, nsec: int):
            cov = covs.get(v.variance)
            if cov is None:
                cov = covs[v.variance] = tuple(velocity_covariance(v))
            raw = pack(
                cdr.HEADER, sec, nsec, head, float(v.east), float(v.north), 0.0, 0.0, 0.0, 0.0, *cov
            )
            return (contract.GNSS_VEL, "geometry_msgs/msg/TwistWithCovarianceStamped",
                    raw, None)  # fmt: skip

        return packer

    def _time_reference(self, source: str):
        lay = _Layout("")
        lay.add("i")
        lay.add("I")
        tail = lay.string(source)
        pack, head = lay.struct().pack, lay.frame

        def packer(tr: GnssTime, sec: int, nsec: int):
            usec, unsec = sec_to_stamp_fields(tr.utc)
            if not _I32[0] <= usec <= _I32[1]:
                return None
            raw = pack(cdr.HEADER, sec, nsec, head, usec, unsec, tail)
            return (contract.GNSS_TIME_REFERENCE, "sensor_msgs/msg/TimeReference",
                    raw, None)  # fmt: skip

        return packer

    def _heading(self, frame_id: str):
        lay = _Layout(frame_id)
        lay.add("37d", 8)
        pack, head = lay.struct().pack, lay.frame

        def values(yaw, yaw_variance, yaw_rate, yaw_rate_variance, sec: int, nsec: int):
            x, y, z, w = quaternion_from_euler(0.0, 0.0, yaw)  # ros_convert.heading_imu
            if yaw_rate is not None:
                rate, rate_cov = float(yaw_rate), (_U, 0.0, 0.0, 0.0, _U, 0.0, 0.0, 0.0,
                                                   float(yaw_rate_variance))  # fmt: skip
            else:
                rate, rate_cov = 0.0, _UNMEASURED
            raw = pack(cdr.HEADER, sec, nsec, head, x, y, z, w, _U, 0.0, 0.0, 0.0, _U, 0.0, 0.0,
                       0.0, yaw_variance, 0.0, 0.0, rate, *rate_cov, 0.0, 0.0, 0.0,
                       *_UNMEASURED)  # fmt: skip
            return (contract.COMPASS_HEADING, "sensor_msgs/msg/Imu", raw, None)

        return _packer_of(values, "yaw", "yaw_variance", "yaw_rate", "yaw_rate_variance")

    def _imu(self, frame_id: str):
        lay = _Layout(frame_id)
        lay.add("37d", 8)
        pack, head = lay.struct().pack, lay.frame

        def part(vec, cov, default):
            if vec is None:
                return (*default, *_UNMEASURED)
            return (*(float(c) for c in vec), *(float(c) for c in cov))

        def packer(s: ImuSample, sec: int, nsec: int):  # ros_convert.imu
            raw = pack(cdr.HEADER, sec, nsec, head,
                       *part(s.orientation, s.orientation_covariance, (0.0, 0.0, 0.0, 1.0)),
                       *part(s.angular_velocity, s.angular_velocity_covariance, (0.0,) * 3),
                       *part(s.linear_acceleration, s.linear_acceleration_covariance,
                             (0.0,) * 3))  # fmt: skip
            return (contract.IMU_DATA, "sensor_msgs/msg/Imu", raw, None)

        return packer

    def _range(self, frame_id: str, c):
        lay = _Layout(frame_id)
        lay.add("B")
        lay.add("5f", 4)
        pack, head = lay.struct().pack, lay.frame
        fov, lo, hi = float(c.field_of_view), float(c.min_range), float(c.max_range)
        if not all(map(_f32_ok, (fov, lo, hi))):
            return None

        topics: dict = {}

        def values(name: str, depth: float, sec: int, nsec: int):
            depth = float(depth)  # ros_convert.range_msg, radiation type ULTRASOUND (0)
            if not _f32_ok(depth):
                return None
            topic = topics.get(name)
            if topic is None:
                topic = topics[name] = contract.sonar_depth(name)
            raw = pack(cdr.HEADER, sec, nsec, head, 0, fov, lo, hi, depth, 0.0)
            return (topic, "sensor_msgs/msg/Range", raw, None)

        return _packer_of(values, "name", "depth")

    def _temperature(self, frame_id: str):
        lay = _Layout(frame_id)
        lay.add("2d", 8)
        pack, head = lay.struct().pack, lay.frame

        def packer(w: WaterTemperature, sec: int, nsec: int):
            raw = pack(cdr.HEADER, sec, nsec, head, float(w.celsius), float(w.variance))
            return (contract.SONAR_WATER_TEMPERATURE, "sensor_msgs/msg/Temperature",
                    raw, None)  # fmt: skip

        return packer
