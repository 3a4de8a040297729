"""replay: topic selection, pacing, re-parsing through the drivers, and the player node."""

from __future__ import annotations

import math

import pytest
from morvarid_bag.player_node import PlayerNode
from morvarid_common.testing import NodeTestContext
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from morvarid_bag import bag, player_node, replay, synthetic


def test_pacer():
    p = replay.Pacer(10 * 10**9, rate=4.0)
    assert p.bag_ns(0.0) == 10 * 10**9
    assert p.bag_ns(2.5) == 20 * 10**9
    assert p.elapsed_for(14 * 10**9) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        replay.Pacer(0, rate=0.0)


def test_default_selection_and_reparse_selection(sensor_bag):
    with bag.BagReader(sensor_bag) as r:
        topics, missing = replay.select_topics(r)
        names = {p.name for p in topics}
        assert {"/imu/data", "/gnss/fix", "/imu/raw", "/thrusters/port/thrust",
                "/mission/plan", "/mission/path"} <= names  # fmt: skip
        assert "/odometry/filtered" not in names and "/sim/ground_truth" not in names
        assert "battery" in missing and "compass/heading" in missing
        plan = next(p for p in topics if p.name == "/mission/plan")
        assert plan.qos["durability"] == "transient_local"
        imu = next(p for p in topics if p.name == "/imu/data")
        assert imu.qos["reliability"] == "best_effort"

        topics, _ = replay.select_topics(r, reparse=True)
        by = {p.name: p for p in topics}
        assert "/imu/data" not in by and "/gnss/fix" not in by and "/sonar/port/depth" not in by
        assert by["/imu/raw"].reparse == "imu" and by["/sonar/nmea"].reparse == "sonar"
        assert "/thrusters/port/thrust" in by

        topics, missing = replay.select_topics(r, ["gnss/fix", "/nope"])
        assert [p.name for p in topics] == ["/gnss/fix"] and missing == ["/nope"]


def test_reparser_uses_the_drivers_pipeline():
    rp = replay.Reparser()
    out = rp.feed("imu", synthetic.nmea(
        "VNYMR,+000.000,+000.000,+000.000,+0.2000,+0.0000,+0.4000,+00.000,+00.000,"
        "-09.810,+0.00000,+0.00000,+0.10000"), 12.5)  # fmt: skip
    ((topic, msg),) = out
    assert topic == "imu/data"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500_000_000)
    # NED yaw 0 (North) is ENU yaw +90 deg; FRD gyro z +0.1 is FLU -0.1
    yaw = 2 * math.atan2(msg.orientation.z, msg.orientation.w)
    assert yaw == pytest.approx(math.pi / 2, abs=1e-6)
    assert msg.angular_velocity.z == pytest.approx(-0.1)
    ((topic, msg),) = rp.feed("sonar", synthetic.tag_block("stbd")
                              + synthetic.nmea("SDDBT,39.4,f,12.0,M,6.6,F"), 1.0)  # fmt: skip
    assert topic == "sonar/stbd/depth" and msg.range == pytest.approx(12.0)
    assert rp.feed("sonar", synthetic.nmea("SDDBT,39.4,f,12.0,M,6.6,F"), 1.0) == []
    assert rp.unrouted == 1
    assert rp.feed("compass", "$HCHDT,90.0,T*00", 2.0) == []  # bad checksum: counted
    assert rp.rejected() == 1
    ((topic, msg),) = rp.feed("compass", synthetic.nmea("HCHDT,90.0,T"), 2.0)
    assert topic == "compass/heading"
    assert 2 * math.atan2(msg.orientation.z, msg.orientation.w) == pytest.approx(0.0, abs=1e-9)


def _play(sensor_bag, extra, topics_to_watch, timeout=30.0):
    """Run a PlayerNode to the end; return {topic: [raw bytes]}, clock list, player."""
    from rosgraph_msgs.msg import Clock

    got = {t: [] for t in topics_to_watch}
    clocks = []
    with NodeTestContext() as ctx:
        sub = Node("sub", context=ctx.context)
        message_class = bag.message_class

        with bag.BagReader(sensor_bag) as r:
            types = dict(r.types)
        derived = {"/imu/data": "sensor_msgs/msg/Imu", "/sonar/port/depth": "sensor_msgs/msg/Range"}
        for t in topics_to_watch:
            qos = QoSProfile(depth=1000)
            if t in ("/mission/plan", "/mission/path"):
                qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
            if t in derived:  # best effort like the drivers, deep enough for a burst
                qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
            sub.create_subscription(message_class(types.get(t) or derived[t]), t,
                                    got[t].append, qos, raw=True)  # fmt: skip
        sub.create_subscription(
            Clock, "clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), 1000
        )
        player = PlayerNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("bag", value=str(sensor_bag)),
                Parameter("start_delay", value=0.2),
                Parameter("wait_for_subscribers", value=",".join([*topics_to_watch, "clock"])),
                *extra,
            ],
        )
        ctx.add(sub, player)
        assert ctx.spin_until(player.done, timeout)
        # the subscriber shares the executor (one callback per spin): on a loaded machine
        # its reliable queues hold most of the bag when the player finishes
        with bag.BagReader(sensor_bag) as r:
            want = {t: r.counts.get(t, 0) for t in topics_to_watch if t not in derived}
            end = r.start_ns + r.duration_ns
        ctx.spin_until(lambda: all(len(got[t]) >= n for t, n in want.items()), timeout)
        # and the clock's last messages (the player's clock reaches the bag's end)
        ctx.spin_until(lambda: bool(clocks) and clocks[-1] >= end - 10**7, 5.0)
        ctx.spin_for(0.3)  # and the best-effort ones still queued
        counts = dict(player.counts)
    return got, clocks, counts


def test_player_publishes_recorded_bytes_with_clock(sensor_bag):
    watch = ["/thrusters/port/thrust", "/mission/plan", "/imu/raw"]
    got, clocks, counts = _play(sensor_bag, [Parameter("rate", value=8.0)], watch)
    with bag.BagReader(sensor_bag) as r:
        rec = {t: [raw for _, _, raw in r.messages([t])] for t in watch}
        times = [t for _, t, _ in r.messages([r.find("thrusters/port/thrust")])]
        start, end = r.start_ns, r.start_ns + r.duration_ns
    for t in watch:  # reliable topics: every message, as the recorded bytes
        assert got[t] == rec[t], t
    assert clocks == sorted(clocks)
    assert clocks[-1] >= times[-1] and clocks[0] <= times[0]
    assert start <= clocks[0] and clocks[-1] <= end + 10**9
    assert counts["published"] > len(rec["/imu/raw"])


def test_player_reparses_raw_sentences(sensor_bag):
    watch = ["/imu/data", "/sonar/port/depth", "/imu/raw"]
    got, _, counts = _play(
        sensor_bag, [Parameter("rate", value=8.0), Parameter("reparse", value=True)], watch
    )
    with bag.BagReader(sensor_bag) as r:
        n_raw = r.counts["/imu/raw"]
        # what the drivers' pipeline makes of the recorded sentences, run here directly
        rp = replay.Reparser()
        expected = 0
        for topic, t, raw in r.messages([r.find(x) for x in replay.RAW_TOPICS]):
            dev = next(d for x, d in replay.RAW_TOPICS.items() if bag.topic_matches(topic, x))
            expected += len(rp.feed(dev, r.decode(topic, raw).data, t * 1e-9))
    assert counts["reparsed"] == expected > n_raw  # imu + gnss + compass + sonars
    assert len(got["/imu/raw"]) == n_raw  # reliable: all of them
    assert got["/imu/data"] and got["/sonar/port/depth"]  # best effort: some at least
    imu = bag.deserialize(got["/imu/data"][0], "sensor_msgs/msg/Imu")
    # recorded $VNYMR yaw 90 (East, NED) -> ENU yaw 0; re-parsed, not the recorded imu/data
    assert imu.orientation.w == pytest.approx(1.0) and imu.header.frame_id == "imu_link"
    depth = bag.deserialize(got["/sonar/port/depth"][0], "sensor_msgs/msg/Range")
    assert depth.range == pytest.approx(12.0) and depth.header.frame_id == "sonar_port_link"


def test_cli_refuses_a_missing_bag_and_bad_rate(tmp_path, capsys):
    assert player_node.replay_main([str(tmp_path / "none")]) == 1
    assert "not a bag directory" in capsys.readouterr().err
    assert player_node.replay_main([str(tmp_path), "--rate", "0"]) == 2


def test_player_turns_off_sim_time_for_itself(sensor_bag):
    with NodeTestContext() as ctx:
        player = PlayerNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("bag", value=str(sensor_bag)),
                Parameter("use_sim_time", value=True),
            ],
        )
        assert player.get_parameter("use_sim_time").value is False
        assert not player.get_clock().ros_time_is_active
        player.close()
        player.destroy_node()
