"""Process-level test: the simulated hull, the real drivers and ekf_node as processes.

``sim_hull_node`` (simulated hull and devices, the clock) writes NMEA / $VNYMR into
pseudo-terminals; ``gnss_node``, ``compass_node`` and ``imu_node`` read them and publish
the sensor topics; ``ekf_node`` fuses them. The test node (same private domain) sends
thrust commands (a straight run, a turn, a straight run) and compares
``odometry/filtered`` with the simulator's ``sim/ground_truth``. All simulated; every
process runs on its own ROS_DOMAIN_ID lease and is killed at the end, pass or fail.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from morvarid_common.paths import config_file
from morvarid_common.testing import NodeProcesses, NodeTestContext
from morvarid_common.timeutil import stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

BIN = Path(sys.executable).parent
SPEEDUP = 4.0
RUN = 80.0  # s of sim time after the EKF's first odometry
SETTLE = 10.0  # s of that not scored (start from rest, filter convergence)


class Pilot(Node):
    """Sends the thrust commands and records truth and estimate (sim time).

    The manoeuvre starts when the first ``odometry/filtered`` arrives (so every run has
    the same start, whatever the processes' start-up times): 60 N per side, a left turn
    (40/80 N) from 30 to 45 s, then straight again.
    """

    def __init__(self, context):
        super().__init__(
            "ekf_process_test",
            context=context,
            parameter_overrides=[Parameter("use_sim_time", value=True)],
        )
        self.port = self.create_publisher(Float64, "thrusters/port/thrust", 10)
        self.stbd = self.create_publisher(Float64, "thrusters/stbd/thrust", 10)
        self.truth: dict[int, tuple] = {}
        self.odom: list[tuple] = []
        self.t_start: float | None = None
        self.create_subscription(Odometry, "sim/ground_truth", self._on_truth, 100)
        self.create_subscription(Odometry, "odometry/filtered", self._on_odom, 100)
        self.create_timer(0.1, self._command)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def elapsed(self) -> float:
        return -1.0 if self.t_start is None else self.now() - self.t_start

    def _command(self) -> None:
        t = self.elapsed()
        if t < 0.0:
            return
        port, stbd = 60.0, 60.0
        if 30.0 <= t < 45.0:
            port, stbd = 40.0, 80.0  # a left turn
        self.port.publish(Float64(data=port))
        self.stbd.publish(Float64(data=stbd))

    @staticmethod
    def _row(msg: Odometry) -> tuple:
        p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        return (stamp_to_sec(msg.header.stamp), p.x, p.y, yaw, tw.linear.x)

    def _on_truth(self, msg: Odometry) -> None:
        row = self._row(msg)
        self.truth[round(row[0] * 100)] = row

    def _on_odom(self, msg: Odometry) -> None:
        row = self._row(msg)
        if self.t_start is None:
            self.t_start = row[0]
        self.odom.append(row)

    def truth_at(self, t: float):
        """Ground truth (50 Hz) interpolated to t, or None outside the record."""
        k = math.floor(t * 50.0 + 1e-6)
        a, b = self.truth.get(2 * k), self.truth.get(2 * k + 2)
        if a is None or b is None:
            return None
        w = (t - a[0]) / (b[0] - a[0])
        yaw = a[3] + w * math.remainder(b[3] - a[3], 2 * math.pi)
        return (t, *(a[i] + w * (b[i] - a[i]) for i in (1, 2)), yaw, a[4] + w * (b[4] - a[4]))


def _cmd(name: str, *params: str, files=()) -> list[str]:
    argv = [str(BIN / name), "--ros-args"]
    for f in files:
        argv += ["--params-file", str(f)]
    for p in ("use_sim_time:=true", *params):
        argv += ["-p", p]
    return argv


def test_ekf_with_the_simulated_hull_and_the_real_drivers(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    dev = run_dir / "dev"
    with NodeTestContext() as ctx, NodeProcesses(ctx.domain_id, log_dir=tmp_path) as procs:
        procs.start(
            "sim_hull",
            _cmd(
                "sim_hull_node",
                f"run_dir:={run_dir}",
                f"speedup:={SPEEDUP}",
                files=[config_file("morvarid_sim", "sim_hull.yaml")],
            ),
        )
        for drv in ("gnss", "compass", "imu"):
            procs.start(
                drv,
                _cmd(
                    f"{drv}_node",
                    f"port:={dev / drv}",
                    files=[config_file("morvarid_drivers", f"{drv}.yaml")],
                ),
            )
        procs.start("ekf", _cmd("ekf_node", files=[config_file("morvarid_ekf", "ekf.yaml")]))
        pilot = Pilot(ctx.context)
        ctx.add(pilot)
        deadline = time.monotonic() + RUN / SPEEDUP + 90.0
        while time.monotonic() < deadline and pilot.elapsed() < RUN:
            ctx.executor.spin_once(timeout_sec=0.05)
            for name, proc in procs.procs.items():
                assert proc.poll() is None, f"{name} exited:\n{procs.log_text(name)[-3000:]}"
        logs = {name: procs.log_text(name)[-2000:] for name in procs.procs}
        assert pilot.t_start is not None, f"no odometry/filtered: {logs}"
        assert pilot.elapsed() >= RUN, f"sim time did not get there: {logs}"

    rows = []
    for t, x, y, yaw, u in pilot.odom:
        tr = pilot.truth_at(t)
        if tr is not None and t >= pilot.t_start + SETTLE:
            rows.append(
                (t, x - tr[1], y - tr[2], math.remainder(yaw - tr[3], 2 * math.pi), u - tr[4])
            )
    e = np.array(rows)
    # odometry keeps coming once the filter has settled (20 Hz of sim time when the box
    # keeps up; a loaded box can skip timer periods at 4x speed-up, so only gaps and a
    # floor are checked; the start-up, where a loaded CI box showed one 1.2 s gap right
    # after the first estimate, is left out like the error statistics)
    stamps = np.array([row[0] for row in pilot.odom if row[0] >= pilot.t_start + SETTLE])
    assert np.max(np.diff(stamps)) < 1.0
    assert len(e) >= 10.0 * (RUN - SETTLE), len(e)
    pos = math.sqrt(np.mean(e[:, 1] ** 2 + e[:, 2] ** 2))
    heading = math.degrees(math.sqrt(np.mean(e[:, 3] ** 2)))
    surge = math.sqrt(np.mean(e[:, 4] ** 2))
    # the issue's figures (over a short run, with the real drivers' quantised sentences)
    assert pos <= 0.4, pos
    assert heading <= 1.0, heading
    assert surge <= 0.05, surge
