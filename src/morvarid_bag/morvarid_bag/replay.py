"""``morvarid replay BAG``: the pure parts of playing a recorded run back.

Topic selection (``select_topics``, with QoS adapted from the recorded offers), the
play time line (``Timeline``: header stamps, log time less the recorder's delay
``DelayEstimator``, or log time; a window on log time; latched topics always sent),
``Pacer`` and ``Reparser`` (raw sentences through the drivers' ``DriverCore`` and
``ros_convert.messages``). ``build_parser`` is the command line; ``player_node`` the
rclpy adapter and ``play_clock`` its clock. Why header timing, the window and pacing:
docs/design/bag.md (replay.py).
"""

from __future__ import annotations

import argparse
import heapq
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from morvarid_common import contract
from morvarid_common.framing import split_tag_block

from . import bag as bagmod

# What is played by default (relative names; only those present in the bag are used).
SENSOR_TOPICS = contract.names(contract.SENSOR)
RAW_TOPICS = {
    contract.GNSS_NMEA: "gnss",
    contract.COMPASS_NMEA: "compass",
    contract.IMU_RAW: "imu",
    contract.SONAR_NMEA: "sonar",
}
# EKF control input (eq 8: x_k = x_{k-1} + T f(x_{k-1}, u_k)) and the plan guidance follows.
INPUT_TOPICS = (
    contract.THRUSTER_PORT,
    contract.THRUSTER_STBD,
    contract.MISSION_PATH,
    contract.MISSION_PLAN,
)
DEFAULT_TOPICS = SENSOR_TOPICS + tuple(RAW_TOPICS) + INPUT_TOPICS
# Topics a re-parse produces, per device (they are then not played from the bag).
DERIVED = {
    "gnss": (contract.GNSS_FIX, contract.GNSS_VEL, contract.GNSS_TIME_REFERENCE),
    "compass": (contract.COMPASS_HEADING,),
    "imu": (contract.IMU_DATA,),
    "sonar": (*contract.SONAR_DEPTH.values(), contract.SONAR_WATER_TEMPERATURE),
}  # fmt: skip


# Topics whose recorded offers are latched: always played, at the window start.
LATCHED = bagmod.LATCHED_TOPICS
ESTIMATE_TOPIC = contract.ODOMETRY
# Start of a replay at the live estimate: the messages logged from this long before the
# first recorded estimate on (what the live EKF had received when it published it).
ESTIMATE_START_MARGIN = 0.3
TIMINGS = ("header", "received", "log")
MAX_LATENCY = 0.9  # s: "received" timing keeps every message within this of its stamp


@dataclass(frozen=True)
class PlayTopic:
    name: str  # as recorded (absolute)
    msgtype: str
    qos: dict  # what to offer (bag.adapt_qos of the recorded offers)
    reparse: str = ""  # device name when this raw topic is re-parsed


def select_topics(reader: bagmod.BagReader, topics=None, reparse: bool = False):
    """The recorded topics to publish, with the QoS to offer for each.

    ``topics``: relative or absolute names (default ``DEFAULT_TOPICS``). With
    ``reparse`` the raw topics are marked for re-parsing and the topics their devices
    produce are left out (the re-parser publishes them).
    """
    wanted = list(topics) if topics else list(DEFAULT_TOPICS)
    if reparse:
        wanted += [t for t in RAW_TOPICS if t not in wanted]
    chosen: dict[str, PlayTopic] = {}
    missing = []
    for rel in wanted:
        name = rel if rel in reader.types else reader.find(bagmod.relative_name(rel))
        if name is None:
            missing.append(rel)
            continue
        dev = ""
        if reparse:
            for raw, device in RAW_TOPICS.items():
                if bagmod.topic_matches(name, raw):
                    dev = device
        qos = (
            bagmod.adapt_qos(reader.offered_qos(name))
            if reader.offered_qos(name)
            else (bagmod.default_qos(name))
        )
        chosen[name] = PlayTopic(name, reader.types[name], qos, dev)
    if reparse:
        devices = {p.reparse for p in chosen.values() if p.reparse}
        for name in list(chosen):
            for dev in devices:
                if any(bagmod.topic_matches(name, d) for d in DERIVED[dev]):
                    del chosen[name]
    return list(chosen.values()), missing


def has_header(msgtype: str) -> bool:
    """True when the message type's first field is a std_msgs/Header."""
    try:
        fields = bagmod.typestore().fielddefs[msgtype][1]
    except KeyError:
        return False
    return bool(fields) and fields[0][0] == "header" and fields[0][1][1] == "std_msgs/msg/Header"


def header_stamp_ns(raw: bytes) -> int | None:
    """The header stamp (ns) of a serialised message whose first field is a Header.

    CDR: a 4-byte encapsulation header (0x0000/0x0002 big endian, 0x0001/0x0003 little
    endian), then ``stamp.sec`` (int32) and ``stamp.nanosec`` (uint32) at offsets 4 and
    8 (both 4-aligned). None for a buffer too short or of another encapsulation; the
    caller checks the first message of each topic against the typestore's decoder.
    """
    if len(raw) < 12 or raw[0] != 0 or raw[1] > 3:
        return None
    order = "little" if raw[1] & 1 else "big"
    sec = int.from_bytes(raw[4:8], order, signed=True)
    nsec = int.from_bytes(raw[8:12], order)
    if nsec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nsec


class DelayEstimator:
    """The recorder's current delay (log time - header stamp), ns: a running median.

    Fed with the stamped messages in log order; ``delay()`` is the median of the last
    ``n`` delays, clipped to [0, ``max_ns``] (0 before any). A headerless message logged
    at ``log_ns`` is taken as received at ``log_ns - delay()``.
    """

    def __init__(self, n: int = 25, max_ns: int = 30_000_000_000):
        self.recent: deque = deque(maxlen=n)
        self.max_ns = int(max_ns)

    def add(self, log_ns: int, stamp_ns: int) -> None:
        self.recent.append(int(log_ns) - int(stamp_ns))

    def delay(self) -> int:
        if not self.recent:
            return 0
        v = sorted(self.recent)[len(self.recent) // 2]
        return min(max(v, 0), self.max_ns)


class Timeline:
    """Recorded messages ``(topic, log_ns, raw)`` (log order) -> play order.

    ``play(items)`` yields ``(play_ns, topic, log_ns, raw)`` sorted by ``play_ns``
    (see the module docstring: with ``timing="header"`` the header stamp for the
    ``stamped`` topics and the log time less the recorder's delay for the rest; with
    ``"received"`` the log time kept within ``max_latency_ns`` after the stamp, and the
    recorder's delay beyond that taken off the headerless ones; with ``"log"`` the log
    time for all), re-ordering within ``reorder_window_ns`` of log time. A message later
    than that goes out at once with the last play time (counted in ``late``). Only
    messages with a play time in [``start_ns``, ``stop_ns``) and a log time at or after
    ``start_log_ns`` are yielded (``skipped`` counts the others); the ``latched`` topics
    are always yielded, those left out by the start filters at the first play time.
    """

    def __init__(
        self,
        stamped: Iterable[str] = (),
        timing: str = "header",
        start_ns: int | None = None,
        stop_ns: int | None = None,
        latched: Iterable[str] = (),
        reorder_window_ns: int = 30_000_000_000,
        max_latency_ns: int = int(MAX_LATENCY * 1e9),
        start_log_ns: int | None = None,
    ):
        if timing not in TIMINGS:
            raise ValueError(f"timing must be one of {TIMINGS}, got {timing!r}")
        self.stamped = set(stamped)
        self.timing = timing
        self.start_ns = start_ns
        self.stop_ns = stop_ns
        self.start_log_ns = start_log_ns
        self.latched = set(latched)
        self.window = int(reorder_window_ns)
        self.max_latency = int(max_latency_ns)
        self.delays = DelayEstimator()
        self.late = 0
        self.skipped = 0
        self.unstamped = 0  # messages of stamped topics with a zero or unreadable stamp
        self._last = None
        self._held: list = []  # latched messages from before the start

    def play_time(self, topic: str, log_ns: int, raw: bytes) -> int:
        log_ns = int(log_ns)
        if self.timing == "log":
            return log_ns
        if topic in self.stamped:
            st = header_stamp_ns(raw)
            if st is not None and st > 0:
                self.delays.add(log_ns, st)
                if self.timing == "header":
                    return st
                return min(max(log_ns, st), st + self.max_latency)
            self.unstamped += 1
        if self.timing == "header":
            return log_ns - self.delays.delay()
        return log_ns - max(self.delays.delay() - self.max_latency, 0)

    def _before_start(self, t: int, log_ns: int) -> bool:
        return (self.start_ns is not None and t < self.start_ns) or (
            self.start_log_ns is not None and log_ns < self.start_log_ns
        )

    def _emit(self, item) -> Iterator[tuple]:
        t, _, topic, log_ns, raw = item
        if self._before_start(t, log_ns):
            if topic in self.latched:
                self._held.append((topic, log_ns, raw))
            else:
                self.skipped += 1
            return
        if self._last is not None and t < self._last:
            self.late += 1
            t = self._last
        self._last = t
        while self._held:  # the latched ones from before the start, at the first time
            h_topic, h_log, h_raw = self._held.pop(0)
            yield t, h_topic, h_log, h_raw
        yield t, topic, log_ns, raw

    def play(self, items: Iterable[tuple[str, int, bytes]]) -> Iterator[tuple]:
        heap: list = []
        for seq, (topic, log_ns, raw) in enumerate(items):
            heapq.heappush(heap, (self.play_time(topic, log_ns, raw), seq, topic, log_ns, raw))
            while heap and heap[0][0] <= log_ns - self.window:
                item = heapq.heappop(heap)
                if self.stop_ns is not None and item[0] >= self.stop_ns:
                    return
                yield from self._emit(item)
        while heap:
            item = heapq.heappop(heap)
            if self.stop_ns is not None and item[0] >= self.stop_ns:
                return
            yield from self._emit(item)
        for h_topic, h_log, h_raw in self._held:  # nothing after the start: still send them
            yield (self._last if self._last is not None else h_log), h_topic, h_log, h_raw
        self._held = []


def first_estimate(reader: bagmod.BagReader) -> tuple[int, int] | None:
    """(header stamp, log time) in ns of the bag's first ``odometry/filtered``, if any."""
    topic = reader.find(ESTIMATE_TOPIC)
    if topic is None:
        return None
    it = reader.messages([topic])
    first = next(it, None)
    it.close()
    if first is None:
        return None
    st = header_stamp_ns(first[2])
    return (st if st else first[1]), first[1]


class Pacer:
    """Bag time <-> player time: bag_ns(elapsed) = start_ns + elapsed * rate.

    ``elapsed`` is steady time since the start of playing (s). Pure arithmetic; the
    node supplies the steady clock.
    """

    def __init__(self, start_ns: int, rate: float = 1.0):
        if not rate > 0:
            raise ValueError("rate must be > 0")
        self.start_ns = int(start_ns)
        self.rate = float(rate)

    def bag_ns(self, elapsed: float) -> int:
        return self.start_ns + int(round(elapsed * self.rate * 1e9))

    def elapsed_for(self, log_ns: int) -> float:
        return (int(log_ns) - self.start_ns) / (self.rate * 1e9)


class Reparser:
    """Recorded raw sentences -> the drivers' ROS messages, through the drivers' code.

    ``feed(device, text, t)`` returns ``[(relative_topic, ros_message), ...]`` stamped
    with ``t`` (the sentence's log time = its original receive time). Configuration is
    each driver's defaults, overridden by ``params`` (``{node_name: {param: value}}``,
    e.g. the ``ros__parameters`` of the profile's driver YAML). Lines the drivers reject
    are counted in ``core.stats`` as the live drivers count them.
    """

    def __init__(self, params: dict | None = None):
        try:
            from morvarid_drivers.core import DriverCore

            from morvarid_drivers import compass, gnss, imu, ros_convert, sonar
        except ImportError as exc:  # pragma: no cover - the drivers package ships with us
            raise bagmod.BagError(f"--reparse needs morvarid_drivers ({exc})") from exc
        self._rc = ros_convert
        params = params or {}

        def cfg(cls, node):
            import dataclasses

            names = {f.name for f in dataclasses.fields(cls)}
            values = {k: v for k, v in (params.get(node) or {}).items() if k in names}
            c = cls(**values)
            c.validate()
            return c

        self.cfg = {
            "gnss": cfg(gnss.GnssConfig, "gnss"),
            "compass": cfg(compass.CompassConfig, "compass"),
            "imu": cfg(imu.ImuConfig, "imu"),
            "sonar": cfg(sonar.SonarConfig, "sonar"),
        }
        self.cores = {
            "gnss": DriverCore(gnss.GnssMapper(self.cfg["gnss"]), gnss.SUPPORTED, self.cfg["gnss"]),
            "compass": DriverCore(
                compass.CompassMapper(self.cfg["compass"]), compass.SUPPORTED, self.cfg["compass"]
            ),
            "imu": DriverCore(imu.ImuMapper(self.cfg["imu"]), imu.SUPPORTED, self.cfg["imu"]),
        }
        sc = self.cfg["sonar"]
        self.sonar_frames = {}
        for i, name in enumerate(sc.names):
            self.cores[f"sonar:{name}"] = DriverCore(
                sonar.SonarMapper(sc, name, sc.offset(i)), sonar.SUPPORTED, sc
            )
            self.sonar_frames[name] = sc.frame_id(i)
        self.unrouted = 0

    def _route(self, device: str, text: str):
        """(core key, the line's TagBlock or None); key None (counted) for a sonar line
        whose TAG block names no configured sounder."""
        if device != "sonar":
            return device, None
        tag = split_tag_block(text)
        if tag is None or f"sonar:{tag.source}" not in self.cores:
            self.unrouted += 1
            return None, None
        return f"sonar:{tag.source}", tag

    def feed(self, device: str, text: str, t: float) -> list:
        key, outputs = self.outputs(device, text, t)
        return [m for o in outputs for m in self._convert(device, key, o, t)]

    def outputs(self, device: str, text: str, t: float) -> tuple[str | None, list]:
        """The driver's own outputs for one recorded line (before the ROS messages):
        ``(core key, [sonar.Depth, gnss fix, ...])``; a sonar line is routed by its TAG
        block's source."""
        key, _ = self._route(device, text)
        if key is None:
            return None, []
        core = self.cores[key]
        data = text if text.endswith(("\r", "\n")) else text + "\r\n"
        _, outputs = core.feed(data.encode("ascii", errors="replace"), t)
        return key, list(outputs)

    def feed_sentence(self, device: str, text: str, t: float) -> list:
        """``feed`` for one already framed sentence (the ingest's: checksum-checked, one
        line, the sonar's TAG block first): straight to the driver's decoder and mapper
        (``DriverCore.handle``), without framing it again; the same outputs and counts."""
        key, outputs = self.sentence_outputs(device, text, t)
        return [m for o in outputs for m in self._convert(device, key, o, t)]

    def sentence_outputs(self, device: str, text: str, t: float) -> tuple[str | None, list]:
        """The driver's outputs for one framed sentence (``feed_sentence`` before the ROS
        messages): ``(core key, outputs)``, ``(None, [])`` for an unrouted sonar line."""
        from morvarid_drivers.framing import Frame

        key, tag = self._route(device, text)
        if key is None:
            return None, []
        if tag is not None:
            text = tag.sentence
        core = self.cores[key]
        if core.stats.first_t is None:
            core.stats.first_t = t
        frame = Frame(text, "too_long" if len(text) > core.assembler.max_length else None)
        return key, core.handle(frame, t)

    def _convert(self, device: str, key: str, out, t: float) -> list:
        c = self.cfg[device]
        frame = self.sonar_frames[key.split(":", 1)[1]] if device == "sonar" else c.frame_id
        return self._rc.messages(out, t, frame, c)

    def rejected(self) -> int:
        return sum(core.stats.rejected_total for core in self.cores.values())


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="morvarid replay",
        description="Play a bag's sensor topics (or re-parse its raw sentences) with clock.",
    )
    ap.add_argument("bag", help="bag directory")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor (>0)")
    ap.add_argument("--reparse", action="store_true",
                    help="re-parse gnss/nmea, compass/nmea, imu/raw, sonar/nmea with the drivers")  # fmt: skip
    ap.add_argument("--topics", nargs="+", metavar="TOPIC",
                    help=f"topics to play (default: {' '.join(DEFAULT_TOPICS)})")  # fmt: skip
    ap.add_argument("--delay", type=float, default=1.0,
                    help="s to wait (steady) before playing, so subscribers connect")  # fmt: skip
    ap.add_argument("--no-clock", action="store_true", help="do not publish clock")
    ap.add_argument(
        "--wait-for",
        nargs="+",
        default=[],
        metavar="TOPIC",
        help="start playing once these topics (or clock, or * for all) have a subscriber",
    )
    ap.add_argument("--driver-params", metavar="YAML",
                    help="ROS parameter file of the drivers (gnss, compass, imu, sonar) for --reparse")  # fmt: skip
    ap.add_argument("--timing", choices=TIMINGS, default="header",
                    help="play at header stamps (headerless: log time less the recorder's delay), at log times kept within 0.9 s of the stamps, or at log times")  # fmt: skip
    ap.add_argument("--start", type=float, default=0.0,
                    help="s after the bag's first message to start playing at")  # fmt: skip
    ap.add_argument("--duration", type=float, default=0.0,
                    help="s of the bag to play from the start (0: to the end)")  # fmt: skip
    ap.add_argument("--start-at-estimate", action="store_true",
                    help="start where the recorded odometry/filtered starts (the live EKF's start)")  # fmt: skip
    ap.add_argument("--pace-topic", default="",
                    help="stamped topic (e.g. odometry/filtered) whose stamps the clock may not lead by more than --max-lead")  # fmt: skip
    ap.add_argument("--max-lead", type=float, default=0.3,
                    help="s of bag time the clock may lead the --pace-topic stamps")  # fmt: skip
    return ap
