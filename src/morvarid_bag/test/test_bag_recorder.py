"""recorder_node in-process: discovery, raw bytes, QoS matching, sim-time log times, labels."""

from __future__ import annotations

import pytest
from morvarid_bag.recorder_node import RecorderNode
from morvarid_common.testing import NodeTestContext
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from rclpy.serialization import serialize_message

from morvarid_bag import bag


def _param(name, value):
    return Parameter(name, value=value)


def _count(rec, topic: str) -> int:
    t = rec.writer.topics.get(topic)
    return t.count if t is not None else 0


def test_records_every_topic_as_published_bytes_with_matching_qos(tmp_path):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import NavSatFix
    from std_msgs.msg import Float64, String

    out = tmp_path / "bag"
    with NodeTestContext() as ctx:
        pub = Node("pub", context=ctx.context)
        latched = pub.create_publisher(
            String, "mission/plan", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        )
        plan = String(data='{"schema": "morvarid.plan/1", "lines": []}')
        latched.publish(plan)  # before the recorder exists: transient local brings it
        fix_pub = pub.create_publisher(NavSatFix, "gnss/fix", qos_profile_sensor_data)
        ignored = pub.create_publisher(Float64, "ignored", 10)
        hidden = pub.create_publisher(Float64, "_private/x", 10)  # hidden: not recorded
        wire = []  # what a raw subscriber receives: the bytes the recorder must store
        pub.create_subscription(
            NavSatFix, "gnss/fix", wire.append, qos_profile_sensor_data, raw=True
        )
        rec = RecorderNode(
            context=ctx.context,
            parameter_overrides=[
                _param("output", str(out)),
                _param("discovery_period", 0.1),
                _param("exclude_topics", "/parameter_events,/ignored"),
                _param("source_label", "lake-trial"),
                _param("custom_data", "morvarid.run=7, operator=crew"),
            ],
        )
        ctx.add(pub, rec)
        assert ctx.spin_until(lambda: "/gnss/fix" in rec.subs and "/mission/plan" in rec.subs)
        fixes = []
        for i in range(20):
            m = NavSatFix()
            m.latitude = 36.0 + i * 1e-5
            m.header.frame_id = "gnss"
            fix_pub.publish(m)
            ignored.publish(Float64(data=1.0))
            hidden.publish(Float64(data=2.0))
            fixes.append(m.latitude)
            ctx.spin_for(0.02)
        # a topic that appears later is picked up by the next discovery
        late = pub.create_publisher(Odometry, "survey/extra_odometry", 10)  # not in the contract
        assert "/survey/extra_odometry" not in rec.subs
        assert ctx.spin_until(lambda: "/survey/extra_odometry" in rec.subs)
        odo = Odometry()
        odo.pose.pose.position.x = 12.5
        late.publish(odo)
        assert ctx.spin_until(lambda: _count(rec, "/survey/extra_odometry") == 1)
        assert ctx.spin_until(lambda: _count(rec, "/gnss/fix") >= 15 and len(wire) >= 15)
        rec.close()
    with bag.BagReader(out) as r:
        assert "/ignored" not in r.types and "/_private/x" not in r.types
        assert r.types["/gnss/fix"] == "sensor_msgs/msg/NavSatFix"
        raws = [raw for _, _, raw in r.messages(["/gnss/fix"])]
        assert len(raws) >= 15
        assert all(raw in wire for raw in raws)  # the bytes on the wire, untouched
        lats = [r.decode("/gnss/fix", x).latitude for x in raws]
        assert all(lat in fixes for lat in lats) and lats == sorted(lats)
        (p,) = [raw for _, _, raw in r.messages(["/mission/plan"])]
        assert p == serialize_message(plan)  # (strings have no padding: deterministic)
        (o,) = [raw for _, _, raw in r.messages(["/survey/extra_odometry"])]
        assert r.decode("/survey/extra_odometry", o).pose.pose.position.x == 12.5
        assert r.types["/survey/extra_odometry"] == "nav_msgs/msg/Odometry"
        assert "/odometry/filtered" not in r.types  # pre-subscribed, never published
        (q_plan,) = r.offered_qos("/mission/plan")
        assert q_plan["durability"] == "transient_local" and q_plan["reliability"] == "reliable"
        (q_fix,) = r.offered_qos("/gnss/fix")
        assert q_fix["reliability"] == "best_effort"
        assert r.custom_data["morvarid.source"] == "lake-trial"
        assert r.custom_data["morvarid.run"] == "7" and r.custom_data["operator"] == "crew"
        assert not r.simulated


def test_sim_time_log_times_and_messages_before_the_first_clock(tmp_path):
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64

    out = tmp_path / "bag"
    with NodeTestContext() as ctx:
        pub = Node("pub", context=ctx.context)
        clock = pub.create_publisher(Clock, "clock", 10)
        data = pub.create_publisher(Float64, "thrusters/port/thrust", 10)
        truth = pub.create_publisher(Odometry, "sim/ground_truth", 10)
        rec = RecorderNode(
            context=ctx.context,
            parameter_overrides=[
                _param("output", str(out)),
                _param("discovery_period", 0.1),
                _param("use_sim_time", True),
            ],
        )
        ctx.add(pub, rec)
        assert ctx.spin_until(lambda: "/thrusters/port/thrust" in rec.subs)
        assert ctx.spin_until(lambda: "/sim/ground_truth" in rec.subs)
        data.publish(Float64(data=-1.0))  # before any clock: held, not logged at t = 0
        assert ctx.spin_until(lambda: len(rec.held) == 1)

        def tick(sec):
            c = Clock()
            c.clock.sec = sec
            clock.publish(c)
            return ctx.spin_until(lambda: rec.get_clock().now().nanoseconds == sec * 10**9)

        for k, sec in enumerate((500, 501, 502)):
            assert tick(sec)
            data.publish(Float64(data=float(k)))
            assert ctx.spin_until(lambda k=k: _count(rec, "/thrusters/port/thrust") == k + 2)
        truth.publish(Odometry())
        assert ctx.spin_until(lambda: _count(rec, "/sim/ground_truth") == 1)
        rec.close()
    with bag.BagReader(out) as r:
        got = [
            (t, r.decode(topic, raw).data)
            for topic, t, raw in r.messages(["/thrusters/port/thrust"])
        ]
        assert got == [
            (500 * 10**9, -1.0),
            (500 * 10**9, 0.0),
            (501 * 10**9, 1.0),
            (502 * 10**9, 2.0),
        ]
        assert r.custom_data["morvarid.source"] == "simulated"  # sim/ground_truth seen
        assert r.custom_data["morvarid.clock"] == "sim"
        assert r.simulated


def test_bad_parameters_fail_at_start(tmp_path):
    with NodeTestContext() as ctx:
        with pytest.raises(ValueError, match="compression"):
            RecorderNode(
                context=ctx.context,
                parameter_overrides=[
                    _param("output", str(tmp_path / "b")),
                    _param("compression", "gzip"),
                ],
            )
        with pytest.raises(ValueError, match="key=value"):
            RecorderNode(
                context=ctx.context,
                parameter_overrides=[
                    _param("output", str(tmp_path / "c")),
                    _param("custom_data", "oops"),
                ],
            )


def test_early_subscription_is_replaced_when_the_offer_does_not_match(tmp_path):
    """Contract topics are subscribed at start; a publisher offering other QoS still works."""
    from nav_msgs.msg import Odometry
    from std_msgs.msg import String

    out = tmp_path / "bag"
    with NodeTestContext() as ctx:
        rec = RecorderNode(
            context=ctx.context,
            parameter_overrides=[_param("output", str(out)), _param("discovery_period", 0.1)],
        )
        assert rec.subs["/sim/ground_truth"].reliability == "reliable"  # the contract's QoS
        assert rec.subs["/mission/path"].durability == "transient_local"
        pub = Node("pub", context=ctx.context)
        # best effort ground truth and a volatile control_mode: incompatible with the above
        gt = pub.create_publisher(Odometry, "sim/ground_truth", qos_profile_sensor_data)
        mode = pub.create_publisher(String, "control_mode", 10)
        ctx.add(pub, rec)
        assert ctx.spin_until(lambda: rec.counts["resubscribed"] >= 2)
        assert rec.subs["/sim/ground_truth"].reliability == "best_effort"
        assert rec.subs["/control_mode"].durability == "volatile"
        assert ctx.spin_until(lambda: pub.count_subscribers("control_mode") >= 1)
        got = 0
        for _ in range(200):
            gt.publish(Odometry())
            mode.publish(String(data="auto"))
            ctx.spin_for(0.01)
            got = _count(rec, "/sim/ground_truth")
            if got >= 5 and _count(rec, "/control_mode") >= 5:
                break
        assert got >= 5 and _count(rec, "/control_mode") >= 5
        rec.close()
    with bag.BagReader(out) as r:
        (q,) = r.offered_qos("/sim/ground_truth")
        assert q["reliability"] == "best_effort"  # the publisher's offer, not the guess
        assert r.simulated
        assert [r.decode(t, raw).data for t, _, raw in r.messages(["/control_mode"])][0] == "auto"


def test_a_replaced_subscription_is_destroyed_without_killing_the_events_executor(tmp_path):
    """Issue 21: the recorder died at start-up about one run in three.

    A pre-subscription that cannot match its publisher (reliable ``gnss/time_reference``
    against the driver's best effort) is replaced, and the old one destroyed at the next
    discovery. With rclpy's default event handlers, a QoS event of the old subscription
    that the middleware had queued in the EventsExecutor before the destroy was then
    dispatched to a destroyed handler: ``InvalidHandle`` out of ``spin_once``, the
    recorder dead. Here the race is forced: a second incompatible publisher queues such
    an event, then the old subscription is destroyed, then the executor spins.
    """
    import time

    from morvarid_common.runner import make_executor
    from sensor_msgs.msg import TimeReference

    out = tmp_path / "bag"
    with NodeTestContext() as ctx:
        pub = Node("pub", context=ctx.context)
        first = pub.create_publisher(TimeReference, "gnss/time_reference", qos_profile_sensor_data)
        rec = RecorderNode(
            context=ctx.context,
            # discovery by hand below, not by the timer
            parameter_overrides=[_param("output", str(out)), _param("discovery_period", 3600.0)],
        )
        # replaced at the first discovery (in __init__), destroyed at the next
        assert rec.subs["/gnss/time_reference"].reliability == "best_effort"
        assert rec._retired
        executor = make_executor([pub, rec], context=ctx.context)
        try:
            end = time.monotonic() + 0.3
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            # a new publisher the retired (reliable) subscription cannot match: the
            # middleware queues an incompatible-QoS event for it in the executor
            second = pub.create_publisher(
                TimeReference, "gnss/time_reference", qos_profile_sensor_data
            )
            time.sleep(0.3)
            rec.discover()  # destroys the retired subscription
            assert not rec._retired
            msg = TimeReference(source="gnss")
            end = time.monotonic() + 5.0
            while time.monotonic() < end and _count(rec, "/gnss/time_reference") < 3:
                second.publish(msg)
                first.publish(msg)
                executor.spin_once(timeout_sec=0.05)  # raised InvalidHandle before the fix
        finally:
            executor.shutdown()
        assert _count(rec, "/gnss/time_reference") >= 3
        assert all(not s.handle.event_handlers for s in rec.subs.values())
        rec.close()
