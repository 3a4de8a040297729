"""recorder_node: every topic of the graph into a rosbag2 MCAP bag (``bag.BagWriter``).

Thin adapter: subscribes to the contract's topics at start, then to each new topic
discovery finds, with the publishers' offered QoS (rosbag2's rule, ``bag.adapt_qos``),
raw CDR bytes to the bag. Log time is the node clock (sim time in simulation); chunks
close by log time and by a steady-clock flush timer; restarted, it adds a split to the
same bag and records the gap. Labels in ``custom_data``. Parameters:
``RecorderConfig``. The details: docs/design/bag.md (recorder_node.py).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from morvarid_common import contract
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from . import bag as bagmod


@dataclass(frozen=True)
class RecorderConfig:
    output: str = param(
        "", "bag directory to create; empty: <run_dir>/bag, else ./morvarid_<date>_<time>"
    )
    run_dir: str = param("", "run directory for the default output (else $MORVARID_RUN_DIR)")
    topics: str = param("", "topics to record, comma separated (empty: every topic)")
    exclude_topics: str = param(
        "/parameter_events,/clock", "topics never recorded, comma separated"
    )
    exclude_regex: str = param("", "regular expression of topic names not to record")
    include_hidden: bool = param(False, "also record hidden topics (a name part starting _)")
    presubscribe: bool = param(
        True,
        "subscribe at start to the contract's topics (bag.CONTRACT_TYPES), not only on discovery",
    )
    discovery_period: float = param(1.0, "s (steady clock) between topic discoveries")
    chunk_interval: float = param(1.0, "s of log time after which a chunk is closed")
    flush_period: float = param(0.5, "s (steady clock) between forced chunk closes")
    chunk_size_kb: int = param(1024, "KiB of messages after which a chunk is closed")
    compression: str = param("zstd", "MCAP chunk compression: zstd, lz4 or none")
    split_size_mb: float = param(0.0, "MiB after which a new .mcap file starts (0: never)")
    split_duration: float = param(0.0, "s of log time per .mcap file (0: never split)")
    queue_depth: int = param(100, "subscription queue depth")
    simulated: bool = param(False, "label the bag morvarid.source: simulated")
    source_label: str = param("", "morvarid.source label when not simulated (default field)")
    custom_data: str = param("", "extra custom_data labels, key=value, comma separated")
    hold_limit: int = param(20000, "messages held while waiting for the first sim clock")
    resume: bool = param(
        False,
        "add a new split to an existing bag instead of refusing it (also when the launcher "
        "restarted this recorder: $MORVARID_RESTART_COUNT > 0)",
    )

    def validate(self) -> None:
        if self.discovery_period <= 0 or self.flush_period <= 0 or self.chunk_interval <= 0:
            raise ValueError("discovery_period, flush_period and chunk_interval must be > 0")
        if self.compression not in ("zstd", "lz4", "none"):
            raise ValueError(f"compression must be zstd, lz4 or none, not {self.compression!r}")
        if self.chunk_size_kb <= 0 or self.queue_depth <= 0 or self.hold_limit < 0:
            raise ValueError("chunk_size_kb and queue_depth must be > 0, hold_limit >= 0")
        if self.split_size_mb < 0 or self.split_duration < 0:
            raise ValueError("split_size_mb and split_duration must be >= 0")
        for item in bagmod.split_list(self.custom_data):
            if "=" not in item:
                raise ValueError(f"custom_data item {item!r} is not key=value")
        if self.exclude_regex:
            re.compile(self.exclude_regex)

    def custom_pairs(self) -> dict:
        return dict(item.split("=", 1) for item in bagmod.split_list(self.custom_data))


def qos_to_dict(profile) -> dict:
    """An rclpy QoSProfile (a publisher's offer) in rosbag2's v9 form."""

    def name(policy) -> str:
        n = getattr(policy, "name", str(policy)).lower()
        return "unknown" if n in ("", "none") else n

    def ns(d):
        return getattr(d, "nanoseconds", None)

    return bagmod.qos_dict(
        reliability=name(profile.reliability),
        durability=name(profile.durability),
        history=name(profile.history),
        depth=int(profile.depth),
        deadline_ns=ns(profile.deadline),
        lifespan_ns=ns(profile.lifespan),
        liveliness=name(profile.liveliness),
        liveliness_lease_ns=ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def request_profile(offers: list[dict], depth: int):
    """The rclpy QoSProfile to subscribe with for a set of offers."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    want = bagmod.adapt_qos(offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=(
            ReliabilityPolicy.RELIABLE
            if want["reliability"] == "reliable"
            else ReliabilityPolicy.BEST_EFFORT
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if want["durability"] == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


@dataclass
class _Sub:
    handle: object
    msgtype: str
    reliability: str
    durability: str


def _restart_count() -> int:
    try:
        return max(0, int(os.environ.get("MORVARID_RESTART_COUNT", "0") or 0))
    except ValueError:
        return 0


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        from rclpy.clock import Clock, ClockType

        self.cfg = declare_config(self, RecorderConfig)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        out = self._output_path()
        custom = {
            "morvarid.recorder": "morvarid_bag recorder_node",
            "morvarid.clock": "sim" if self.sim_time else "ros",
        }
        custom.update(self.cfg.custom_pairs())
        custom[bagmod.SOURCE_KEY] = (
            "simulated"
            if self.cfg.simulated or custom.get(bagmod.SOURCE_KEY) == "simulated"
            else self.cfg.source_label or custom.get(bagmod.SOURCE_KEY) or "field"
        )
        restart = _restart_count()
        self.writer = bagmod.BagWriter(
            out,
            resume=self.cfg.resume or restart > 0,
            resume_note=f"recorder restarted (restart {restart})" if restart else "resumed",
            chunk_interval=self.cfg.chunk_interval,
            chunk_size=self.cfg.chunk_size_kb * 1024,
            compression=self.cfg.compression,
            split_size=int(self.cfg.split_size_mb * 1024 * 1024),
            split_duration=self.cfg.split_duration,
            custom_data=custom,
        )
        self.only = set(bagmod.split_list(self.cfg.topics))
        self.exclude = set(bagmod.split_list(self.cfg.exclude_topics))
        self.exclude_re = re.compile(self.cfg.exclude_regex) if self.cfg.exclude_regex else None
        self.subs: dict[str, _Sub] = {}
        self.offers: dict[str, list] = {}  # topic -> publishers' QoS offers (discovery)
        self._retired: list = []  # replaced subscriptions, destroyed at the next discovery
        self.skipped: dict[str, str] = {}  # topic -> reason (logged once)
        self.held: list[tuple[str, bytes]] = []
        self.counts = {
            "written": 0,
            "held_dropped": 0,
            "write_errors": 0,
            "bad_topics": 0,
            "resubscribed": 0,
        }
        self._closed = False
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discover_timer = self.create_timer(
            self.cfg.discovery_period, self.discover, clock=steady
        )
        self._flush_timer = self.create_timer(self.cfg.flush_period, self.flush, clock=steady)
        self._diag = DiagnosticsTimer(self, self.status)
        self._jump_handle = None
        if self.sim_time:
            from rclpy.clock import JumpThreshold
            from rclpy.duration import Duration

            self._jump_handle = self.get_clock().create_jump_callback(
                JumpThreshold(min_forward=Duration(nanoseconds=1), min_backward=None),
                post_callback=self._on_clock_jump,
            )
        if self.writer.resumed_after:
            cut = self.writer.repair_earlier()
            self.get_logger().warning(
                f"recording to {out}: new split {self.writer.files[0].path} after "
                f"{self.writer.resumed_after} (restart {restart}); the gap is in the metadata"
                + (f"; repairing {', '.join(cut)}" if cut else "")
            )
        else:
            self.get_logger().info(f"recording to {out}")
        if self.cfg.presubscribe:
            self.presubscribe()
        self.discover()

    # -- setup ----------------------------------------------------------------------
    def _output_path(self) -> Path:
        if self.cfg.output:
            return Path(self.cfg.output).expanduser()
        run_dir = self.cfg.run_dir or os.environ.get("MORVARID_RUN_DIR", "")
        if run_dir:
            return Path(run_dir).expanduser() / "bag"
        import datetime as dt

        from rclpy.clock import Clock, ClockType

        ns = Clock(clock_type=ClockType.SYSTEM_TIME).now().nanoseconds
        stamp = dt.datetime.fromtimestamp(ns / 1e9).strftime("%Y%m%d_%H%M%S")
        return Path.cwd() / f"morvarid_{stamp}"

    def _wanted(self, topic: str) -> bool:
        from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden

        if topic in self.exclude or (self.exclude_re and self.exclude_re.search(topic)):
            return False
        if not self.cfg.include_hidden and topic_or_service_is_hidden(topic):
            return False
        if self.only:
            return topic in self.only or bagmod.relative_name(topic) in self.only
        return True

    def _skip(self, topic: str, reason: str) -> None:
        if topic not in self.skipped:
            self.skipped[topic] = reason
            self.counts["bad_topics"] += 1
            self.get_logger().warning(f"not recording {topic}: {reason}")

    def _subscribe(self, topic: str, msgtype: str, want: dict) -> bool:
        """(Re)create the raw subscription of ``topic`` with the QoS ``want``."""
        try:
            cls = bagmod.message_class(msgtype)
        except (ImportError, AttributeError, ValueError) as exc:
            self._skip(topic, f"cannot import {msgtype}: {exc}")
            return False
        old = self.subs.pop(topic, None)
        if old is not None:
            # destroyed at the next discovery, not inside this callback (the executor
            # may hold a ready handler for it); its messages are ignored from now on
            self._retired.append(old.handle)
        box: list = []
        handle = self.create_subscription(
            cls,
            topic,
            lambda data, t=topic, b=box: self.on_message(t, data, b[0]),
            request_profile([want], self.cfg.queue_depth),
            raw=True,
            # no QoS event handlers: rclpy's default ones (an incompatible-QoS warning)
            # are waitables the EventsExecutor may still have an event queued for when
            # this subscription is replaced and destroyed, and dispatching it raised
            # InvalidHandle out of spin_once (issue 21). The recorder reads the offers
            # itself at every discovery and matches them (``discover``).
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        )
        box.append(handle)
        self.subs[topic] = _Sub(handle, msgtype, want["reliability"], want["durability"])
        return True

    def presubscribe(self) -> None:
        """Subscribe to the contract's topics now, with the contract's QoS.

        Discovery takes up to ``discovery_period`` (and more for DDS to match), which at
        a sim speedup is seconds of sim time lost at the start of a run: the first GNSS
        fixes the EKF initialises from. ``discover`` corrects the QoS when a publisher
        offers something these subscriptions cannot match.
        """
        for rel, msgtype in bagmod.CONTRACT_TYPES.items():
            topic = self.resolve_topic_name(rel)
            if self._wanted(topic) and bagmod.ensure_type(msgtype):
                self._subscribe(topic, msgtype, bagmod.default_qos(rel))

    def discover(self) -> None:
        """Subscribe to every wanted topic of the graph; fix QoS/type of early ones."""
        if self._closed:
            return
        while self._retired:
            self.destroy_subscription(self._retired.pop())
        for topic, types in self.get_topic_names_and_types():
            if topic in self.skipped or not self._wanted(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # only subscribers so far; look again later
            msgtype = types[0]
            if len(set(types)) > 1:
                self.get_logger().warning(f"{topic} has several types {types}: using {msgtype}")
            offers = [qos_to_dict(i.qos_profile) for i in infos if i.topic_type == msgtype]
            self.offers[topic] = offers
            want = bagmod.adapt_qos(offers)
            sub = self.subs.get(topic)
            if sub is not None and sub.msgtype != msgtype:
                if self.writer.has_topic(topic):
                    self._skip(topic, f"type changed from {sub.msgtype} to {msgtype}")
                    continue
                sub = None  # pre-subscribed with the contract's type: take the real one
            if sub is None:
                if not bagmod.ensure_type(msgtype):
                    self._skip(topic, f"no message definition for {msgtype}")
                    continue
                self._subscribe(topic, msgtype, want)
            elif (sub.reliability == "reliable" and want["reliability"] != "reliable") or (
                sub.durability == "transient_local" and want["durability"] != "transient_local"
            ):
                self.counts["resubscribed"] += 1
                self._subscribe(topic, msgtype, want)  # incompatible request: match the offer
            if bagmod.topic_matches(topic, contract.SIM_GROUND_TRUTH):
                self.writer.set_custom_data(bagmod.SOURCE_KEY, "simulated")

    def _register(self, topic: str) -> bool:
        """Add ``topic`` to the bag at its first message, with the publishers' offers."""
        sub = self.subs.get(topic)
        if sub is None:
            return False
        offers = self.offers.get(topic)
        if offers is None:
            infos = self.get_publishers_info_by_topic(topic)
            offers = [qos_to_dict(i.qos_profile) for i in infos if i.topic_type == sub.msgtype]
        try:
            self.writer.add_topic(topic, sub.msgtype, offers)
        except bagmod.BagError as exc:
            self._skip(topic, str(exc))
            return False
        if bagmod.topic_matches(topic, contract.SIM_GROUND_TRUTH):
            self.writer.set_custom_data(bagmod.SOURCE_KEY, "simulated")
        return True

    # -- data -----------------------------------------------------------------------
    def on_message(self, topic: str, data: bytes, handle=None) -> None:
        if self._closed or topic in self.skipped:
            return
        sub = self.subs.get(topic)
        if handle is not None and (sub is None or sub.handle is not handle):
            return  # a retired subscription (replaced by one matching the offers)
        if not self.writer.has_topic(topic) and not self._register(topic):
            return
        now = self.get_clock().now().nanoseconds
        if self.sim_time and now == 0:
            if len(self.held) < self.cfg.hold_limit:
                self.held.append((topic, data))
            else:
                self.counts["held_dropped"] += 1
            return
        if self.held:
            self._flush_held(now)
        self._write(topic, now, data)

    def _flush_held(self, now: int) -> None:
        held, self.held = self.held, []
        for t, d in held:
            self._write(t, now, d)

    def _on_clock_jump(self, _jump) -> None:
        """First sim clock (a jump from time zero): write the held messages at it."""
        if self.held and not self._closed:
            now = self.get_clock().now().nanoseconds
            if now > 0:
                self._flush_held(now)

    def _write(self, topic: str, log_ns: int, data: bytes) -> None:
        try:
            self.writer.write(topic, log_ns, data)
            self.counts["written"] += 1
        except (bagmod.BagError, OSError, ValueError) as exc:
            self.counts["write_errors"] += 1
            self.get_logger().error(f"cannot write {topic}: {exc}", throttle_duration_sec=5.0)

    def flush(self) -> None:
        if self._closed:
            return
        try:
            self.writer.flush()
        except OSError as exc:
            self.counts["write_errors"] += 1
            self.get_logger().error(f"flush failed: {exc}", throttle_duration_sec=5.0)

    def status(self) -> Status:
        c = self.counts
        level = OK
        msg = f"recording {len(self.writer.topics)} topics ({len(self.subs)} subscriptions)"
        if c["write_errors"]:
            level, msg = ERROR, f"{c['write_errors']} write errors"
        elif c["bad_topics"] or c["held_dropped"]:
            level, msg = WARN, f"{c['bad_topics']} topics not recordable"
        return Status(
            level,
            msg,
            {
                "bag": str(self.writer.path),
                "topics": len(self.writer.topics),
                "subscriptions": len(self.subs),
                "messages": self.writer.message_count,
                "pending_in_chunk": self.writer.pending,
                "chunks_closed": self.writer.chunks_closed,
                "held_for_clock": len(self.held),
                **c,
                "source": self.writer.custom_data.get(bagmod.SOURCE_KEY, ""),
            },
        )

    def close(self) -> None:
        """Write the held messages, finish the MCAP and metadata.yaml (SIGINT/SIGTERM)."""
        if self._closed:
            return
        self._closed = True
        if self.held:
            for t, d in self.held:
                self._write(t, 0, d)
            self.held = []
        self.writer.close()
        text = f"bag closed: {self.writer.path} ({self.writer.message_count} messages)"
        if self.context.ok():
            self.get_logger().info(text)
        else:  # shut down by a signal: rosout is gone, say it on stderr
            import sys

            print(f"[recorder] {text}", file=sys.stderr, flush=True)


def main(args=None) -> int:
    from morvarid_common.runner import run_node

    return run_node(lambda: RecorderNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
