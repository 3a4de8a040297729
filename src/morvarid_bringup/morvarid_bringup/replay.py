"""``morvarid replay BAG``: play a recorded run back so the EKF and guidance run again.

The player (``player_node``) publishes the recorded sensor topics (and the thruster
commands the EKF uses as its control input, and the latched plan) with their original
timing, ``--rate`` times faster on request, and publishes ``clock``
(rosgraph_msgs/Clock) with the bag's log time, so nodes started with
``use_sim_time:=true`` run on the recorded time line. Messages are published as the
recorded CDR bytes (``publisher.publish(bytes)``): no deserialise/serialise round trip.

With ``--reparse`` the derived sensor topics are not taken from the bag; the recorded
raw sentences (``gnss/nmea``, ``compass/nmea``, ``imu/raw``, ``sonar/nmea``) are fed
through the drivers' own pure pipeline (``morvarid_drivers.core.DriverCore`` with the
device mappers and ``ros_convert``) at their log times, which is how a crew checks a
driver change against a field bag.

This module holds the pure parts (topic selection, pacing, re-parsing) and the CLI;
``player_node.py`` is the thin rclpy adapter.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass

from . import bag as bagmod

# What is played by default (relative names; only those present in the bag are used).
SENSOR_TOPICS = (
    "gnss/fix",
    "gnss/vel",
    "gnss/time_reference",
    "compass/heading",
    "imu/data",
    "sonar/port/depth",
    "sonar/center/depth",
    "sonar/stbd/depth",
    "sonar/water_temperature",
    "battery",
)
RAW_TOPICS = {
    "gnss/nmea": "gnss",
    "compass/nmea": "compass",
    "imu/raw": "imu",
    "sonar/nmea": "sonar",
}
# EKF control input (eq 8: x_k = x_{k-1} + T f(x_{k-1}, u_k)) and the plan guidance follows.
INPUT_TOPICS = ("thrusters/port/thrust", "thrusters/stbd/thrust", "mission/path", "mission/plan")
DEFAULT_TOPICS = SENSOR_TOPICS + tuple(RAW_TOPICS) + INPUT_TOPICS
# Topics a re-parse produces, per device (they are then not played from the bag).
DERIVED = {
    "gnss": ("gnss/fix", "gnss/vel", "gnss/time_reference"),
    "compass": ("compass/heading",),
    "imu": ("imu/data",),
    "sonar": ("sonar/port/depth", "sonar/center/depth", "sonar/stbd/depth",
              "sonar/water_temperature"),
}  # fmt: skip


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


_TAG = re.compile(r"^\\s:([^*\\,]+)")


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
        self._mods = {"gnss": gnss, "compass": compass, "imu": imu, "sonar": sonar}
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

    def feed(self, device: str, text: str, t: float) -> list:
        key = device
        if device == "sonar":
            m = _TAG.match(text)
            name = m.group(1) if m else None
            if name is None or f"sonar:{name}" not in self.cores:
                self.unrouted += 1
                return []
            key = f"sonar:{name}"
        core = self.cores[key]
        data = text if text.endswith(("\r", "\n")) else text + "\r\n"
        _, outputs = core.feed(data.encode("ascii", errors="replace"), t)
        return [m for o in outputs for m in self._convert(device, key, o, t)]

    def _convert(self, device: str, key: str, out, t: float) -> list:
        rc, m = self._rc, self._mods
        c = self.cfg[device]
        if device == "gnss":
            if isinstance(out, m["gnss"].GnssFix):
                return [("gnss/fix", rc.navsatfix(out, t, c.frame_id))]
            if isinstance(out, m["gnss"].GnssVelocity):
                return [("gnss/vel", rc.twist(out, t, c.frame_id))]
            if isinstance(out, m["gnss"].GnssTime):
                return [("gnss/time_reference", rc.time_reference(out, t, c.time_ref_source))]
        elif device == "compass" and isinstance(out, m["compass"].Heading):
            return [("compass/heading", rc.heading_imu(out, t, c.frame_id))]
        elif device == "imu" and isinstance(out, m["imu"].ImuSample):
            return [("imu/data", rc.imu(out, t, c.frame_id))]
        elif device == "sonar":
            frame = self.sonar_frames[key.split(":", 1)[1]]
            if isinstance(out, m["sonar"].Depth):
                msg = rc.range_msg(out, t, frame, c.field_of_view, c.min_range, c.max_range)
                return [(f"sonar/{out.name}/depth", msg)]
            if isinstance(out, m["sonar"].WaterTemperature):
                return [("sonar/water_temperature", rc.temperature(out, t, frame))]
        return []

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
    return ap


def main(argv=None) -> int:
    """``morvarid replay BAG [--rate X] [--reparse] [--topics ...]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    args = build_parser().parse_args(argv)
    if not args.rate > 0:
        print("error: --rate must be > 0", file=sys.stderr)
        return 2
    try:
        bagmod.BagReader(args.bag).close()  # fail early with a clear message
    except bagmod.BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    from morvarid_common.runner import run_node
    from rclpy.parameter import Parameter

    from .player_node import PlayerNode

    overrides = [
        Parameter("bag", Parameter.Type.STRING, str(args.bag)),
        Parameter("rate", Parameter.Type.DOUBLE, float(args.rate)),
        Parameter("reparse", Parameter.Type.BOOL, bool(args.reparse)),
        Parameter("topics", Parameter.Type.STRING, ",".join(args.topics or [])),
        Parameter("start_delay", Parameter.Type.DOUBLE, float(args.delay)),
        Parameter("publish_clock", Parameter.Type.BOOL, not args.no_clock),
        Parameter("driver_params", Parameter.Type.STRING, args.driver_params or ""),
        Parameter("wait_for_subscribers", Parameter.Type.STRING, ",".join(args.wait_for)),
    ]
    return run_node(
        lambda: PlayerNode(parameter_overrides=overrides), ["morvarid-replay", *ros_args]
    )
