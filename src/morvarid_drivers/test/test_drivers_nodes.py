"""In-process node tests: each driver node reads a pty (as from the simulator) and
publishes; sim time stamps; diagnostics; a port that vanishes and comes back."""

from __future__ import annotations

import math
import os
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common.testing import FakePty, NodeTestContext
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix, Range, Temperature, TimeReference
from std_msgs.msg import String


class Inbox:
    def __init__(self, node, pairs):
        self.msgs = {topic: [] for topic, _, _ in pairs}
        for topic, typ, qos in pairs:
            node.create_subscription(typ, topic, self.msgs[topic].append, qos)

    def __getitem__(self, topic):
        return self.msgs[topic]


def diag_values(msgs, name=None):
    for arr in reversed(msgs):
        for st in arr.status:
            if name is None or st.name.endswith(name):
                return st, {kv.key: kv.value for kv in st.values}
    return None, {}


def level_of(msgs, name=None):
    st, _ = diag_values(msgs, name)
    return None if st is None else st.level


def connected(node):
    return all(i.reader.state().connected for i in node.inputs)


@pytest.fixture
def ctx():
    with NodeTestContext() as c:
        yield c


def test_gnss_node_publishes_fix_velocity_time_raw_and_diagnostics(ctx, tmp_path):
    from morvarid_drivers.gnss_node import GnssNode

    dev = FakePty(tmp_path / "gnss").open()
    try:
        node = GnssNode(
            context=ctx.context, parameter_overrides=[Parameter("port", value=dev.link)]
        )
        ctx.add(node)
        box = Inbox(
            node,
            [
                ("gnss/fix", NavSatFix, qos_profile_sensor_data),
                ("gnss/vel", TwistWithCovarianceStamped, qos_profile_sensor_data),
                ("gnss/time_reference", TimeReference, qos_profile_sensor_data),
                ("gnss/nmea", String, 100),
                ("diagnostics", DiagnosticArray, 10),
            ],
        )
        assert ctx.spin_until(lambda: connected(node), 10)
        ctx.spin_for(0.3)  # let the subscriptions match
        dev.write_lines(
            [
                "GPGGA,080000.00,3651.38706,N,05322.14000,E,1,10,0.9,0.00,M,0.0,M,,",
                "GPRMC,080000.00,A,3651.38706,N,05322.14000,E,1.944,0.0,150618,5.3,E,A",
                "GPGSV,3,1,10,02,48,298,44",
            ]
        )
        os.write(dev.master, b"$GPGGA,bad*00\r\n")
        assert ctx.spin_until(
            lambda: box["gnss/fix"] and box["gnss/vel"] and box["gnss/time_reference"], 10
        )
        assert ctx.spin_until(lambda: len(box["gnss/nmea"]) == 4, 5)
        fix = box["gnss/fix"][0]
        assert fix.latitude == pytest.approx(36.856451, abs=1e-6)
        assert fix.header.frame_id == "gnss_link" and fix.status.status == 0
        vel = box["gnss/vel"][0].twist.twist.linear
        assert vel.y == pytest.approx(1.0, abs=1e-3) and abs(vel.x) < 1e-9  # North at 1 m/s
        tr = box["gnss/time_reference"][0]
        assert tr.time_ref.sec == 1529049600 and tr.source == "gnss"
        assert box["gnss/nmea"][0].data.startswith("$GPGGA,080000.00")
        assert ctx.spin_until(lambda: diag_values(box["diagnostics"])[1].get("good") == "2", 5)
        st, v = diag_values(box["diagnostics"])
        assert v["rejected_unsupported"] == "1" and v["rejected_bad_checksum"] == "1"
        assert v["connected"] == "True" and v["port"] == dev.link
        # data stops: WARN (stale), then ERROR (lost) with the default timeouts 1 s / 5 s
        assert ctx.spin_until(lambda: level_of(box["diagnostics"]) == b"\x01", 5)
        assert "stale" in diag_values(box["diagnostics"])[0].message
    finally:
        dev.close()


def test_stamps_follow_sim_time(ctx, tmp_path):
    from morvarid_drivers.compass_node import CompassNode

    dev = FakePty(tmp_path / "compass").open()
    try:
        node = CompassNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("port", value=dev.link),
                Parameter("use_sim_time", value=True),
            ],
        )
        clock_pub = node.create_publisher(Clock, "/clock", 10)
        ctx.add(node)
        box = Inbox(node, [("compass/heading", Imu, qos_profile_sensor_data)])
        sim_t = 5000.25
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = 5000, 250_000_000
        assert ctx.spin_until(lambda: connected(node), 10)
        end = time.monotonic() + 2.0
        while node.now_sec() < sim_t and time.monotonic() < end:
            clock_pub.publish(msg)
            ctx.spin_for(0.05)
        assert node.now_sec() == pytest.approx(sim_t)
        dev.write_lines(["TIROT,-60.0,A", "HCHDT,90.0,T"])
        assert ctx.spin_until(lambda: box["compass/heading"], 10)
        h = box["compass/heading"][0]
        assert h.header.stamp.sec == 5000 and h.header.stamp.nanosec == 250_000_000
        yaw = 2 * math.atan2(h.orientation.z, h.orientation.w)
        assert yaw == pytest.approx(0.0, abs=1e-9)  # 90 deg true = East
        assert h.angular_velocity.z == pytest.approx(math.radians(1.0))  # 60 deg/min to port
        assert h.linear_acceleration_covariance[0] == -1.0
        assert h.orientation_covariance[8] == pytest.approx(math.radians(1.0) ** 2)
    finally:
        dev.close()


def test_imu_node(ctx, tmp_path):
    from morvarid_drivers.imu_node import ImuNode

    dev = FakePty(tmp_path / "imu").open()
    try:
        node = ImuNode(context=ctx.context, parameter_overrides=[Parameter("port", value=dev.link)])
        ctx.add(node)
        box = Inbox(node, [("imu/data", Imu, qos_profile_sensor_data), ("imu/raw", String, 100)])
        assert ctx.spin_until(lambda: connected(node), 10)
        ctx.spin_for(0.3)
        body = (
            "VNYMR,+090.000,+000.000,+000.000,+0.2700,+0.0000,+0.3850,"
            "+0.000,+0.000,-9.810,+0.00000,+0.00000,+0.10000"
        )
        dev.write_lines([body])
        assert ctx.spin_until(lambda: box["imu/data"] and box["imu/raw"], 10)
        m = box["imu/data"][0]
        assert m.header.frame_id == "imu_link"
        assert 2 * math.atan2(m.orientation.z, m.orientation.w) == pytest.approx(0.0, abs=1e-9)
        assert m.linear_acceleration.z == pytest.approx(9.81)
        assert m.angular_velocity.z == pytest.approx(-0.1)  # FRD z down -> FLU z up
        assert box["imu/raw"][0].data.startswith("$VNYMR,+090.000")
    finally:
        dev.close()


def test_sonar_node_three_named_inputs_and_a_port_that_comes_back(ctx, tmp_path):
    from morvarid_drivers.framing import LineAssembler
    from morvarid_drivers.sonar_node import SonarNode

    names = ["port", "center", "stbd"]
    devs = [FakePty(tmp_path / f"sonar_{n}").open() for n in names]
    try:
        node = SonarNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("ports", value=[d.link for d in devs]),
                Parameter("offsets", value=[0.3, 0.4, 0.5]),
                Parameter("reconnect_initial", value=0.05),
                Parameter("reconnect_max", value=0.2),
            ],
        )
        ctx.add(node)
        topics = [(f"sonar/{n}/depth", Range, qos_profile_sensor_data) for n in names]
        box = Inbox(
            node,
            topics
            + [
                ("sonar/water_temperature", Temperature, qos_profile_sensor_data),
                ("sonar/nmea", String, 100),
                ("diagnostics", DiagnosticArray, 10),
            ],
        )
        assert ctx.spin_until(lambda: connected(node), 10)
        ctx.spin_for(0.3)
        for i, d in enumerate(devs):
            d.write_lines(
                [f"SDDPT,{5.0 + i:.2f},0.30,100.0"] + (["SDMTW,19.5,C"] if i == 1 else [])
            )
        assert ctx.spin_until(
            lambda: all(box[f"sonar/{n}/depth"] for n in names) and box["sonar/water_temperature"],
            10,
        )
        got = [box[f"sonar/{n}/depth"][0] for n in names]
        assert [r.range for r in got] == pytest.approx([5.3, 6.4, 7.5])
        assert [r.header.frame_id for r in got] == [f"sonar_{n}_link" for n in names]
        assert got[0].radiation_type == Range.ULTRASOUND
        temp = box["sonar/water_temperature"][0]
        assert (
            temp.temperature == pytest.approx(19.5) and temp.header.frame_id == "sonar_center_link"
        )
        # the raw topic tags each sentence with its sounder (NMEA 4.10 TAG block)
        assert ctx.spin_until(lambda: len(box["sonar/nmea"]) == 4, 5)
        tags = {LineAssembler().feed((m.data + "\r\n").encode())[0].tag for m in box["sonar/nmea"]}
        assert {t.split("*")[0] for t in tags} == {"s:port", "s:center", "s:stbd"}

        # the starboard sounder disappears: diagnostics ERROR for it; back: data again
        devs[2].close()
        assert ctx.spin_until(lambda: level_of(box["diagnostics"], "stbd") == b"\x02", 10)
        st, v = diag_values(box["diagnostics"], "stbd")
        assert "port not open" in st.message and v["connected"] == "False"
        devs[2].open()
        assert ctx.spin_until(lambda: node.inputs[2].reader.state().opens == 2, 10)
        assert ctx.spin_until(lambda: node.inputs[2].reader.state().connected, 10)
        devs[2].write_lines(["SDDPT,8.00,0.30,100.0"])
        assert ctx.spin_until(lambda: len(box["sonar/stbd/depth"]) == 2, 10)
        assert box["sonar/stbd/depth"][1].range == pytest.approx(8.5)
    finally:
        for d in devs:
            d.close()
