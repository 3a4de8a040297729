"""player_node: publish a bag's recorded topics with their timing and ``clock``.

Thin adapter around ``replay`` (topics, ``Timeline``, ``Reparser``), ``play_clock``
(the clock and pacing state machine) and ``bag.BagReader``. It paces on the steady
clock (never on sim time), publishes recorded bytes as they are and re-parsed topics as
messages, ``clock`` and ``diagnostics``; ``replay_main`` is ``morvarid replay``.
Parameters: ``PlayerConfig``. Pacing and the parameters in full: docs/design/bag.md
(player_node.py).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from morvarid_common import contract, qos
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import OK, WARN, DiagnosticsTimer, Status
from rclpy.node import Node

from . import bag as bagmod
from . import replay
from .play_clock import PlayClock

# PlayerConfig fields that are PlayClock's own parameters
PLAY_CLOCK_PARAMS = (
    "rate", "clock_period", "publish_clock", "start_delay", "wait_timeout", "match_settle",
    "max_lead", "pace_stall", "pace_timeout", "pace_topic",
)  # fmt: skip


@dataclass(frozen=True)
class PlayerConfig:
    bag: str = param("", "bag directory to play")
    rate: float = param(1.0, "playback speed factor")
    reparse: bool = param(False, "re-parse the raw sentence topics with the drivers' parsers")
    topics: str = param("", "topics to play, comma separated (empty: replay.DEFAULT_TOPICS)")
    start_delay: float = param(1.0, "s (steady) to wait before playing")
    publish_clock: bool = param(True, "publish rosgraph_msgs/Clock on clock")
    clock_period: float = param(0.01, "s of bag time between clock messages at most")
    tick: float = param(0.005, "s (steady) between player wake-ups")
    exit_when_done: bool = param(True, "exit (code 0) after the last message")
    queue_depth: int = param(
        1000, "publisher history depth: reliable subscribers that lag keep every message"
    )
    driver_params: str = param("", "drivers' ROS parameter YAML used by reparse")
    wait_for_subscribers: str = param(
        "",
        "topics (comma separated, clock included; * = every played topic; topic@node: "
        "a subscription of that node) that must have a subscriber before playing starts",
    )
    wait_timeout: float = param(30.0, "s (steady) to wait for those subscribers at most")
    match_settle: float = param(
        0.5, "s (steady) to wait once they are there (the other side of the DDS match)"
    )
    timing: str = param(
        "header", "play time: header (stamps; headerless: log less recorder delay) or log"
    )
    start: float = param(0.0, "s after the bag's first message to start playing at")
    duration: float = param(0.0, "s of the bag to play from the start (0: to the end)")
    start_at_estimate: bool = param(
        False, "start where the recorded odometry/filtered starts (the live EKF's start)"
    )
    reorder_window: float = param(30.0, "s of log time within which messages are re-ordered")
    pace_topic: str = param(
        "", "stamped topic whose newest stamp the clock may lead by max_lead at most"
    )
    max_lead: float = param(0.3, "s of bag time the clock may lead the pace_topic stamps")
    pace_stall: float = param(
        0.5, "s (steady) held without a pace_topic message before the lead is extended"
    )
    pace_timeout: float = param(5.0, "s (steady) of pace_topic silence after which pacing stops")

    def validate(self) -> None:
        if not self.bag:
            raise ValueError("parameter bag is required")
        if self.timing not in replay.TIMINGS:
            raise ValueError(f"timing must be one of {replay.TIMINGS}, got {self.timing!r}")
        if self.start < 0 or self.duration < 0 or self.reorder_window <= 0:
            raise ValueError("start and duration must be >= 0, reorder_window > 0")
        if not self.max_lead > 0 or not self.pace_timeout > 0 or not self.pace_stall > 0:
            raise ValueError("max_lead, pace_stall and pace_timeout must be > 0")
        if not self.rate > 0:
            raise ValueError("rate must be > 0")
        if self.match_settle < 0:
            raise ValueError("match_settle must be >= 0")
        if self.start_delay < 0 or not self.clock_period > 0 or not self.tick > 0:
            raise ValueError("start_delay must be >= 0, clock_period and tick > 0")
        if self.queue_depth <= 0:
            raise ValueError("queue_depth must be > 0")


def _load_driver_params(path: str) -> dict:
    if not path:
        return {}
    import yaml

    with open(path, encoding="utf-8") as f:
        doc = yaml.safe_load(f) or {}
    out = {}
    for node, body in doc.items():
        name = str(node).strip("/").split("/")[-1]
        out[name] = (body or {}).get("ros__parameters", {}) or {}
    return out


class PlayerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("player", **kwargs)
        from rclpy.clock import Clock, ClockType

        self.cfg = declare_config(self, PlayerConfig)
        if self.get_parameter("use_sim_time").value:  # e.g. a profile-wide use_sim_time
            from rclpy.parameter import Parameter

            self.set_parameters([Parameter("use_sim_time", value=False)])
            self.get_logger().warning("the player is the clock source: use_sim_time set false")
        try:
            self.reader = bagmod.BagReader(self.cfg.bag)
        except bagmod.BagError as exc:
            raise ValueError(str(exc)) from exc
        topics, missing = replay.select_topics(
            self.reader, bagmod.split_list(self.cfg.topics) or None, self.cfg.reparse
        )
        if missing and self.cfg.topics:
            self.get_logger().warning(f"not in the bag: {', '.join(missing)}")
        self.reparser = (
            replay.Reparser(_load_driver_params(self.cfg.driver_params))
            if self.cfg.reparse
            else None
        )
        self.topics = {p.name: p for p in topics}
        self.pubs = {}
        for p in topics:
            self.pubs[p.name] = self.create_publisher(
                bagmod.message_class(p.msgtype), p.name, self._profile(p.qos, self.cfg.queue_depth)
            )
        self.derived_pubs = {}
        if self.reparser is not None:
            self._make_derived_publishers()
        self.clock_pub = None
        if self.cfg.publish_clock:
            from rosgraph_msgs.msg import Clock as ClockMsg

            self._clock_cls = ClockMsg
            self.clock_pub = self.create_publisher(ClockMsg, contract.CLOCK_TOPIC, qos.CLOCK)
        self._wait_pubs = self._wait_set()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._t_created = self.steady.now().nanoseconds
        self.timeline = self._timeline()
        c = self.cfg
        self.play = PlayClock(
            self.timeline.play(self.reader.messages(self.topics)),
            self._t_created,
            **{k: getattr(c, k) for k in PLAY_CLOCK_PARAMS},
            pace=bool(c.pace_topic),
        )
        self.counts = {"published": 0, "reparsed": 0}
        if c.pace_topic:
            self._pace_sub = self._make_pace_subscription()
        self._done = False
        self.exit_code = 0
        self._timer = self.create_timer(self.cfg.tick, self.step, clock=self.steady)
        self._diag = DiagnosticsTimer(self, self.status)
        self.get_logger().info(
            f"playing {len(self.topics)} topics of {self.reader.path} at x{self.cfg.rate:g}"
            + (" (re-parsing raw sentences)" if self.reparser else "")
        )

    def _timeline(self) -> replay.Timeline:
        """The play order of the selected topics, with the window of the parameters."""
        r = self.reader
        stamped = [name for name, p in self.topics.items() if replay.has_header(p.msgtype)]
        # probes on a reader of their own (the player's reader keeps one iterator)
        with bagmod.BagReader(self.cfg.bag) as probe:
            for name in stamped:  # the byte-offset stamp against the decoder, first message
                it = probe.messages([name])
                first = next(it, None)
                it.close()
                if first is None:
                    continue
                st = probe.decode(name, first[2]).header.stamp
                if replay.header_stamp_ns(first[2]) != st.sec * 1_000_000_000 + st.nanosec:
                    raise ValueError(f"{name}: cannot read the header stamp of its messages")
            first_estimate = replay.first_estimate(probe) if self.cfg.start_at_estimate else None
        latched = [
            n for n in self.topics if any(bagmod.topic_matches(n, t) for t in replay.LATCHED)
        ]
        start = r.start_ns + int(self.cfg.start * 1e9)
        start_log = None
        if self.cfg.start_at_estimate:
            first = first_estimate
            if first is None:
                self.get_logger().warning("start_at_estimate: the bag has no odometry/filtered")
            else:
                start_log = first[1] - int(replay.ESTIMATE_START_MARGIN * 1e9)
                start = max(start, first[0] - int(replay.ESTIMATE_START_MARGIN * 1e9))
        stop = start + int(self.cfg.duration * 1e9) if self.cfg.duration > 0 else None
        self._window = (start, stop)
        return replay.Timeline(
            stamped,
            self.cfg.timing,
            start_ns=r.start_ns + int(self.cfg.start * 1e9) if self.cfg.start > 0 else None,
            stop_ns=stop,
            latched=latched,
            reorder_window_ns=int(self.cfg.reorder_window * 1e9),
            start_log_ns=start_log,
        )

    def _make_pace_subscription(self):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        rel = bagmod.relative_name(self.cfg.pace_topic)
        cls = bagmod.message_class(bagmod.CONTRACT_TYPES.get(rel, "nav_msgs/msg/Odometry"))
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        return self.create_subscription(cls, self.cfg.pace_topic, self._on_pace, qos, raw=True)

    def _on_pace(self, raw: bytes) -> None:
        self.play.heard(replay.header_stamp_ns(raw), self.steady.now().nanoseconds)

    def _wait_set(self) -> dict:
        """What must be subscribed before playing (``wait_for_subscribers``).

        ``{key: (publisher, node or "")}``; an item ``topic@node`` needs a subscription
        of that node (e.g. ``imu/data@ekf``: the recorder subscribing is not enough).
        """
        names = bagmod.split_list(self.cfg.wait_for_subscribers)
        pubs = {}
        for item in names:
            name, _, node = item.partition("@")
            if name == "*":
                pubs.update({t: (p, node) for t, p in self.pubs.items()})
                continue
            if bagmod.relative_name(name) == contract.CLOCK_TOPIC:
                if self.clock_pub is not None:
                    pubs[item] = (self.clock_pub, node)
                continue
            want = bagmod.relative_name(name)
            hit = [t for t in self.pubs if t == name or bagmod.topic_matches(t, want)]
            hit += [rel for rel in self.derived_pubs if bagmod.topic_matches("/" + rel, want)]
            if not hit:
                self.get_logger().warning(f"wait_for_subscribers: {name} is not played")
            for t in hit:
                pubs[f"{t}@{node}" if node else t] = (
                    self.pubs.get(t) or self.derived_pubs[t],
                    node,
                )
        return pubs

    @staticmethod
    def _profile(q: dict, depth: int):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            depth=max(depth, int(q.get("depth") or 0)),
            reliability=ReliabilityPolicy.RELIABLE
            if q["reliability"] == "reliable"
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if q["durability"] == "transient_local"
            else DurabilityPolicy.VOLATILE,
        )

    def _make_derived_publishers(self) -> None:
        from geometry_msgs.msg import TwistWithCovarianceStamped
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu, NavSatFix, Range, Temperature, TimeReference

        # the drivers' sensor-data QoS (best effort), with a deeper history
        sensor = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.cfg.queue_depth,
            reliability=ReliabilityPolicy.BEST_EFFORT,
        )

        # the raw topics' namespace (recorded absolute names) is kept for derived topics
        prefix = ""
        for p in self.topics.values():
            if p.reparse:
                rel = next(r for r in replay.RAW_TOPICS if bagmod.topic_matches(p.name, r))
                prefix = p.name[: -len(rel)]
                break
        types = {
            contract.GNSS_FIX: NavSatFix,
            contract.GNSS_VEL: TwistWithCovarianceStamped,
            contract.GNSS_TIME_REFERENCE: TimeReference,
            contract.COMPASS_HEADING: Imu,
            contract.IMU_DATA: Imu,
            contract.SONAR_WATER_TEMPERATURE: Temperature,
        }
        for name in self.reparser.cfg["sonar"].names:
            types[contract.sonar_depth(name)] = Range
        for rel, cls in types.items():
            self.derived_pubs[rel] = self.create_publisher(cls, (prefix or "/") + rel, sensor)

    # -- playing --------------------------------------------------------------------
    def done(self) -> bool:
        return self._done and self.cfg.exit_when_done

    def _publish_clock(self, log_ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(log_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def step(self) -> None:
        if self._done:
            return
        for kind, value in self.play.step(self.steady.now().nanoseconds, self._unmatched):
            if kind == "clock":
                self._publish_clock(value)
            elif kind == "play":
                play_ns, topic, _log_ns, raw = value
                self._play(topic, play_ns, raw)
            else:
                self.get_logger().warning(value)
        if self.play.done:
            self._finish()

    def _unmatched(self) -> list[str]:
        out = []
        for key, (pub, node) in self._wait_pubs.items():
            if pub.get_subscription_count() < 1:
                out.append(key)
            elif node and not any(
                i.node_name == node for i in self.get_subscriptions_info_by_topic(pub.topic_name)
            ):
                out.append(key)
        return out

    def _play(self, topic: str, play_ns: int, raw: bytes) -> None:
        p = self.topics[topic]
        self.pubs[topic].publish(raw)
        self.counts["published"] += 1
        if p.reparse and self.reparser is not None:
            text = self.reader.decode(topic, raw).data
            for rel, msg in self.reparser.feed(p.reparse, text, play_ns * 1e-9):
                pub = self.derived_pubs.get(rel)
                if pub is not None:
                    pub.publish(msg)
                    self.counts["reparsed"] += 1

    def _finish(self) -> None:
        self._done = True
        self.get_logger().info(
            f"replay done: {self.counts['published']} messages"
            + (f", {self.counts['reparsed']} re-parsed" if self.reparser else "")
        )

    def status(self) -> Status:
        values = {**self.counts, **self.play.counts}
        values["bag"] = self.cfg.bag
        values["clock_ns"] = self.play.last_clock
        values["timing"] = self.cfg.timing
        values["window_ns"] = f"{self._window[0]}..{self._window[1] or 'end'}"
        values["reordered_late"] = self.timeline.late
        values["skipped_before_start"] = self.timeline.skipped
        values["pacing"] = self.play.pacing
        if self.reparser is not None:
            values["reparse_rejected"] = self.reparser.rejected()
            values["reparse_unrouted"] = self.reparser.unrouted
        level = OK
        msg = "done" if self._done else "playing"
        if self.reparser is not None and (self.reparser.rejected() or self.reparser.unrouted):
            level, msg = WARN, f"{msg}; some recorded sentences were rejected by the drivers"
        return Status(level, msg, values)

    def close(self) -> None:
        if getattr(self, "reader", None) is not None:
            self.reader.close()
            self.reader = None


def replay_main(argv=None) -> int:
    """``morvarid replay BAG [--rate X] [--reparse] [--topics ...]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    args = replay.build_parser().parse_args(argv)
    if not args.rate > 0:
        print("error: --rate must be > 0", file=sys.stderr)
        return 2
    if args.start < 0 or args.duration < 0 or not args.max_lead > 0:
        print("error: --start and --duration must be >= 0, --max-lead > 0", file=sys.stderr)
        return 2
    try:
        bagmod.BagReader(args.bag).close()  # fail early with a clear message
    except bagmod.BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    from morvarid_common.runner import run_node
    from rclpy.parameter import Parameter

    overrides = [
        Parameter("bag", Parameter.Type.STRING, str(args.bag)),
        Parameter("rate", Parameter.Type.DOUBLE, float(args.rate)),
        Parameter("reparse", Parameter.Type.BOOL, bool(args.reparse)),
        Parameter("topics", Parameter.Type.STRING, ",".join(args.topics or [])),
        Parameter("start_delay", Parameter.Type.DOUBLE, float(args.delay)),
        Parameter("publish_clock", Parameter.Type.BOOL, not args.no_clock),
        Parameter("driver_params", Parameter.Type.STRING, args.driver_params or ""),
        Parameter("wait_for_subscribers", Parameter.Type.STRING, ",".join(args.wait_for)),
        Parameter("timing", Parameter.Type.STRING, args.timing),
        Parameter("start", Parameter.Type.DOUBLE, float(args.start)),
        Parameter("duration", Parameter.Type.DOUBLE, float(args.duration)),
        Parameter("start_at_estimate", Parameter.Type.BOOL, bool(args.start_at_estimate)),
        Parameter("pace_topic", Parameter.Type.STRING, args.pace_topic),
        Parameter("max_lead", Parameter.Type.DOUBLE, float(args.max_lead)),
    ]
    return run_node(
        lambda: PlayerNode(parameter_overrides=overrides), ["morvarid-replay", *ros_args]
    )


def main(args=None) -> int:
    from morvarid_common.runner import run_node

    return run_node(lambda: PlayerNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
