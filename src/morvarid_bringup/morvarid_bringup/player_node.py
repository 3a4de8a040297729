"""player_node: publish a bag's recorded topics with their timing and ``clock``.

Thin adapter around ``replay.py`` (topic selection, ``Pacer``, ``Reparser``) and
``bag.BagReader``. The player is the clock source of a replay, so it paces itself on
the steady clock (a ROS clock of type STEADY_TIME) and never runs on sim time itself
(a ``use_sim_time:=true`` given to it, e.g. profile-wide, is turned off with a
warning). Every ``tick`` it publishes, in log-time order, the messages whose log time
has come, publishing ``clock`` = the message's log time before any message that is
ahead of the last clock sent (so no subscriber ever sees data from its future);
between messages the clock advances at the start of a tick, at least every
``clock_period`` of bag time, never past the next message. A sim-time recorder logs a
replayed message at its original log time, or later by at most about ``rate * tick``
when its executor takes the next clock message first (the receive-time logging of any
sim-time recorder has that granularity; header stamps are unchanged). Recorded bytes
go out as they are (``publish(bytes)``); re-parsed topics are published as messages.

Parameters: ``bag``, ``rate``, ``reparse``, ``topics``, ``start_delay``,
``publish_clock``, ``clock_period``, ``tick``, ``exit_when_done``, ``queue_depth``,
``driver_params``, ``wait_for_subscribers`` (start only once these topics have a
subscriber, e.g. ``gnss/fix,imu/data,clock`` for the EKF), ``wait_timeout``.
Publishes the selected topics under their recorded names, ``clock`` and
``diagnostics``. With ``exit_when_done`` the process exits 0 after the last message.
"""

from __future__ import annotations

from dataclasses import dataclass

from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import OK, WARN, DiagnosticsTimer, Status
from rclpy.node import Node

from . import bag as bagmod
from . import replay
from .recorder_node import _split_list, message_class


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
        "topics (comma separated, clock included; * = every played topic) that must "
        "have a subscriber before playing starts",
    )
    wait_timeout: float = param(30.0, "s (steady) to wait for those subscribers at most")

    def validate(self) -> None:
        if not self.bag:
            raise ValueError("parameter bag is required")
        if not self.rate > 0:
            raise ValueError("rate must be > 0")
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
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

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
            self.reader, _split_list(self.cfg.topics) or None, self.cfg.reparse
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
                message_class(p.msgtype), p.name, self._profile(p.qos, self.cfg.queue_depth)
            )
        self.derived_pubs = {}
        if self.reparser is not None:
            self._make_derived_publishers()
        self.clock_pub = None
        if self.cfg.publish_clock:
            from rosgraph_msgs.msg import Clock as ClockMsg

            self._clock_cls = ClockMsg
            self.clock_pub = self.create_publisher(
                ClockMsg, "clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                              durability=DurabilityPolicy.VOLATILE)
            )  # fmt: skip
        self._wait_pubs = self._wait_set()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._t_created = self.steady.now().nanoseconds
        self._iter = self.reader.messages(self.topics)
        self._next = None
        self._pacer: replay.Pacer | None = None
        self._t_play = 0
        self._last_clock = -1
        self._clock_period_ns = int(self.cfg.clock_period * 1e9)
        self.counts = {"published": 0, "reparsed": 0, "late_max_ms": 0.0}
        self._done = False
        self.exit_code = 0
        self._timer = self.create_timer(self.cfg.tick, self.step, clock=self.steady)
        self._diag = DiagnosticsTimer(self, self.status)
        self.get_logger().info(
            f"playing {len(self.topics)} topics of {self.reader.path} at x{self.cfg.rate:g}"
            + (" (re-parsing raw sentences)" if self.reparser else "")
        )

    def _wait_set(self) -> dict:
        """Publishers that need a subscriber before playing (``wait_for_subscribers``)."""
        names = _split_list(self.cfg.wait_for_subscribers)
        pubs = {}
        for name in names:
            if name == "*":
                pubs.update(self.pubs)
                continue
            if bagmod.relative_name(name) == "clock":
                if self.clock_pub is not None:
                    pubs["clock"] = self.clock_pub
                continue
            want = bagmod.relative_name(name)
            hit = [t for t in self.pubs if t == name or bagmod.topic_matches(t, want)]
            hit += [rel for rel in self.derived_pubs if bagmod.topic_matches("/" + rel, want)]
            if not hit:
                self.get_logger().warning(f"wait_for_subscribers: {name} is not played")
            for t in hit:
                pubs[t] = self.pubs.get(t) or self.derived_pubs[t]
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
            "gnss/fix": NavSatFix,
            "gnss/vel": TwistWithCovarianceStamped,
            "gnss/time_reference": TimeReference,
            "compass/heading": Imu,
            "imu/data": Imu,
            "sonar/water_temperature": Temperature,
        }
        for name in self.reparser.cfg["sonar"].names:
            types[f"sonar/{name}/depth"] = Range
        for rel, cls in types.items():
            self.derived_pubs[rel] = self.create_publisher(cls, (prefix or "/") + rel, sensor)

    # -- playing --------------------------------------------------------------------
    def done(self) -> bool:
        return self._done and self.cfg.exit_when_done

    def _publish_clock(self, log_ns: int) -> None:
        if self.clock_pub is None or log_ns <= self._last_clock:
            return
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(log_ns), 1_000_000_000)
        self.clock_pub.publish(msg)
        self._last_clock = int(log_ns)

    def step(self) -> None:
        if self._done:
            return
        now = self.steady.now().nanoseconds
        if self._pacer is None:
            waited = (now - self._t_created) * 1e-9
            if waited < self.cfg.start_delay:
                return
            missing = self._unmatched()
            if missing:
                if waited < self.cfg.start_delay + self.cfg.wait_timeout:
                    return
                self.get_logger().warning(
                    f"playing although nothing subscribes to {', '.join(missing)} yet"
                )
                self._wait_pubs = {}
            self._next = next(self._iter, None)
            if self._next is None:
                self._finish()
                return
            self._pacer = replay.Pacer(self._next[1], self.cfg.rate)
            self._t_play = now
            self._publish_clock(self._next[1])
        elapsed = (now - self._t_play) * 1e-9
        target = self._pacer.bag_ns(elapsed)
        # the clock advances first (never past the next message), then the due messages
        # go out, each preceded by clock = its log time when that is ahead of the clock
        if self._next is not None and target - self._last_clock >= self._clock_period_ns:
            self._publish_clock(min(target, self._next[1]))
        while self._next is not None and self._next[1] <= target:
            topic, log_ns, raw = self._next
            if log_ns > self._last_clock:
                self._publish_clock(log_ns)
            self._play(topic, log_ns, raw)
            late = (target - log_ns) / (self.cfg.rate * 1e6)
            if late > self.counts["late_max_ms"]:
                self.counts["late_max_ms"] = round(late, 2)
            self._next = next(self._iter, None)
        if self._next is None:
            self._finish()

    def _unmatched(self) -> list[str]:
        return [name for name, pub in self._wait_pubs.items() if pub.get_subscription_count() < 1]

    def _play(self, topic: str, log_ns: int, raw: bytes) -> None:
        p = self.topics[topic]
        self.pubs[topic].publish(raw)
        self.counts["published"] += 1
        if p.reparse and self.reparser is not None:
            text = self.reader.decode(topic, raw).data
            for rel, msg in self.reparser.feed(p.reparse, text, log_ns * 1e-9):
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
        values = dict(self.counts)
        values["bag"] = self.cfg.bag
        values["clock_ns"] = self._last_clock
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


def main(args=None) -> int:
    from morvarid_common.runner import run_node

    return run_node(lambda: PlayerNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
