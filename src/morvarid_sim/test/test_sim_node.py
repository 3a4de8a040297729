"""sim_hull_node in-process (private domain): topics, clock, commands, real pty output."""

from __future__ import annotations

import math

import pynmea2
import pytest
import serial
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import stamp_to_sec
from morvarid_sim.sim_hull_node import SimHullNode
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float64


def make_node(ctx, run_dir, **params):
    overrides = [Parameter("use_sim_time", value=True), Parameter("run_dir", value=str(run_dir))]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return SimHullNode(context=ctx.context, parameter_overrides=overrides)


class Probe:
    def __init__(self, ctx):
        import rclpy

        self.node = rclpy.create_node("sim_probe", context=ctx.context)
        self.gt: list[tuple[float, Odometry]] = []
        self.clock: list[float] = []
        self.battery: list[BatteryState] = []
        self.node.create_subscription(
            Odometry,
            "sim/ground_truth",
            lambda m: self.gt.append((stamp_to_sec(m.header.stamp), m)),
            # deep reader queues: at 20-25x a tick's burst must wait for a busy executor
            10000,
        )
        self.node.create_subscription(
            Clock,
            "clock",
            lambda m: self.clock.append(stamp_to_sec(m.clock)),
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.BEST_EFFORT),
        )
        self.node.create_subscription(
            BatteryState, "battery", self.battery.append, qos_profile_sensor_data
        )
        self.port = self.node.create_publisher(Float64, "thrusters/port/thrust", 10)
        self.stbd = self.node.create_publisher(Float64, "thrusters/stbd/thrust", 10)

    def command(self, port: float, stbd: float) -> None:
        self.port.publish(Float64(data=port))
        self.stbd.publish(Float64(data=stbd))


def drain(ctx, sim, probe, wall=60.0) -> None:
    """Stop the simulator's timers and take what it already sent: on a loaded machine the
    probe's queue lags the hull by many seconds of sim time (one callback per spin)."""
    ctx.executor.remove_node(sim)
    t_end = sim.engine.t
    assert ctx.spin_until(lambda: probe.gt and probe.gt[-1][0] >= t_end - 0.021, timeout=wall), (
        f"ground truth stuck at {probe.gt[-1][0] if probe.gt else None} < {t_end}"
    )
    ctx.spin_for(0.1)
    ctx.executor.add_node(sim)  # so that the context destroys it


def test_node_runs_publishes_and_writes_valid_nmea(tmp_path):
    with NodeTestContext() as ctx:
        # cmd_timeout 3 s of sim time is 150 ms of wall time at 20x: the loop below
        # re-sends the command every spin, which a loaded machine can delay past 25 ms
        sim = make_node(ctx, tmp_path, speedup=20.0, cmd_timeout=3.0)
        probe = Probe(ctx)
        ctx.add(sim, probe.node)
        gnss = serial.Serial(str(tmp_path / "dev" / "gnss"), timeout=0)
        imu = serial.Serial(str(tmp_path / "dev" / "imu"), timeout=0)
        data = {"gnss": b"", "imu": b""}
        try:

            def spin_until_sim(t_end, cmd=None, wall=60.0):
                def done():
                    data["gnss"] += gnss.read(65536)
                    data["imu"] += imu.read(65536)
                    if cmd is not None:
                        probe.command(*cmd)
                    return sim.engine.t >= t_end

                assert ctx.spin_until(done, timeout=wall), f"sim stuck at {sim.engine.t}"

            spin_until_sim(40.0, cmd=(60.0, 60.0))
            u_run = sim.engine.sim.state[3]
            t_stop = sim.engine.t
            spin_until_sim(t_stop + 18.0)  # no more commands: timeout -> zero thrust
            drain(ctx, sim, probe)
            data["gnss"] += gnss.read(65536)
            data["imu"] += imu.read(65536)
        finally:
            gnss.close()
            imu.close()
        assert sim.counts["commands"] > 10
        assert u_run == pytest.approx(1.185, rel=0.03)
        assert max(abs(x) for x in sim.engine.sim.thrust) < 1e-6  # lag decayed to zero
        assert sim.counts["command_timeouts"] >= 1
        assert sim.engine.sim.state[3] < 0.6 * u_run
        # clock: sim time in whole steps, increasing
        assert len(probe.clock) > 1000
        assert all(b > a for a, b in zip(probe.clock, probe.clock[1:], strict=False))
        assert all(abs(t * 100 - round(t * 100)) < 1e-6 for t in probe.clock[:50])
        # ground truth: map -> base_link, stamped in sim time at 50 Hz
        t, m = probe.gt[-1]
        assert m.header.frame_id == "map" and m.child_frame_id == "base_link"
        assert probe.gt[1][0] - probe.gt[0][0] == pytest.approx(0.02)
        assert m.pose.pose.position.x > 30.0
        assert abs(m.pose.pose.orientation.w) == pytest.approx(1.0)
        # battery: simulated pack draining
        assert probe.battery and probe.battery[-1].voltage < 14 * 4.2
        assert 0.99 < probe.battery[-1].percentage < 1.0
        # the real ptys carried valid sentences
        glines = data["gnss"].decode("ascii").split("\r\n")[1:-1]  # first may be partial
        assert len(glines) > 100
        for line in glines:
            pynmea2.parse(line, check=True)
        vlines = data["imu"].decode("ascii").split("\r\n")[1:-1]
        assert len(vlines) > 1000
        from morvarid_sim.sentences import checksum

        for line in vlines:
            body, cs = line[1:].split("*")
            assert int(cs, 16) == checksum(body)
        assert sim.devices.devices["gnss"].stats.dropped_writes == 0


def _ground_truth_at_speedup(tmp_path, speedup: float) -> dict[float, tuple]:
    with NodeTestContext() as ctx:
        sim = make_node(
            ctx, tmp_path / str(speedup), speedup=speedup, u0=1.0, yaw0=0.3, current_east=0.1
        )
        probe = Probe(ctx)
        ctx.add(sim, probe.node)
        assert ctx.spin_until(lambda: sim.engine.t >= 5.0, timeout=60.0)
        drain(ctx, sim, probe)
        return {
            round(t, 3): (m.pose.pose.position.x, m.pose.pose.position.y, m.twist.twist.linear.x)
            for t, m in probe.gt
        }


def test_results_do_not_depend_on_speedup(tmp_path):
    fast = _ground_truth_at_speedup(tmp_path, 25.0)
    paced = _ground_truth_at_speedup(tmp_path, 5.0)
    common = sorted(set(fast) & set(paced))
    assert len(common) > 100
    for t in common:
        assert fast[t] == paced[t]
    x, y, u = fast[common[-1]]
    assert math.hypot(x, y) > 3.0
