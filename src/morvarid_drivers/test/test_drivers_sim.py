"""Process level: the simulated hull's ptys feed the four driver processes, and what they
publish agrees with the simulator's ground truth within its (simulated) noise.

sim_hull_node (use_sim_time, speed-up 4) drives straight East on 60 N per thruster that
this test commands; the compass pty disappears for 2 s of sim time and comes back. The
drivers run as real processes from their default parameter files, their ports pointed at
``$RUN_DIR/dev/<device>`` as in the sim profile; they are started before the simulator,
so they also show that a port which does not exist yet is retried until it appears.
Errors are judged against the sim's error model (config/sim_hull.yaml defaults): GNSS
0.7 m white + 0.2 m bias per axis, velocity 0.05 m/s, compass 0.5 deg, IMU yaw 0.5 deg /
gyro 0.002 rad/s / accel 0.05 m/s^2, sounder 0.03 m.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pymap3d
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common.paths import config_file
from morvarid_common.testing import NodeProcesses, NodeTestContext
from morvarid_common.timeutil import stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu, NavSatFix, Range, Temperature, TimeReference
from std_msgs.msg import Float64

BIN = Path(sys.executable).parent
DROPOUT = (24.0, 26.0)  # compass gone, sim s
MIN_SPAN = 12.0  # sim s of data every stream must cover
DATUM = (36.856451, 53.369, 0.0)


def assert_rate(stamps, rate, name):
    """The stream covers MIN_SPAN s at >= 90 % of its nominal rate (its first messages
    may be lost while DDS discovery matches this test's subscriptions)."""
    stamps = np.asarray(stamps)
    assert stamps.size, name
    span = stamps.max() - stamps.min()
    assert span >= MIN_SPAN, (name, span)
    assert stamps.size >= 0.9 * rate * span, (name, stamps.size, span)


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class Truth:
    def __init__(self):
        self.rows = []

    def add(self, msg: Odometry):
        p, t = msg.pose.pose, msg.twist.twist
        self.rows.append(
            (
                stamp_to_sec(msg.header.stamp),
                p.position.x,
                p.position.y,
                yaw_of(p.orientation),
                t.linear.x,
                t.linear.y,
                t.angular.z,
            )
        )

    def at(self, ts):
        """Ground truth linearly interpolated at the stamps ``ts`` (yaw unwrapped)."""
        a = np.array(self.rows)
        a[:, 3] = np.unwrap(a[:, 3])
        return {k: np.interp(ts, a[:, 0], a[:, i]) for i, k in enumerate("txyPuvr") if i} | {
            "psi": np.interp(ts, a[:, 0], a[:, 3])
        }


def test_drivers_follow_the_simulated_hull(tmp_path):
    from morvarid_sim.engine import build_models
    from morvarid_sim.sensors import sonar_position

    from morvarid_sim.config import SimConfig

    run_dir = tmp_path / "run"
    dev = run_dir / "dev"
    with NodeTestContext() as ctx, NodeProcesses(ctx.domain_id, tmp_path / "log") as procs:
        # the drivers start first: their ports do not exist yet, they retry until the
        # simulator creates them (reconnect_max 1 s so they find them quickly)
        def driver(name, *params):
            argv = [str(BIN / f"{name}_node"), "--ros-args", "--params-file"]
            argv += [str(config_file("morvarid_drivers", f"{name}.yaml"))]
            for p in ("use_sim_time:=true", "reconnect_max:=1.0", *params):
                argv += ["-p", p]
            procs.start(name, argv)

        driver("gnss", f"port:={dev / 'gnss'}")
        driver("compass", f"port:={dev / 'compass'}")
        driver("imu", f"port:={dev / 'imu'}")
        ports = ",".join(f'"{dev / n}"' for n in ("sonar_port", "sonar_center", "sonar_stbd"))
        d = SimConfig().sonar_transducer_depth  # offsets: depth below the surface
        driver("sonar", f"ports:=[{ports}]", f"offsets:=[{d}, {d}, {d}]")
        procs.start(
            "sim_hull",
            [
                str(BIN / "sim_hull_node"),
                "--ros-args",
                "-p",
                "use_sim_time:=true",
                "-p",
                "speedup:=4.0",
                "-p",
                f"run_dir:={run_dir}",
                "-p",
                f'device_dropouts:="[[compass, {DROPOUT[0]}, {DROPOUT[1]}]]"',
                # the sounders' gross errors off: this test checks the drivers' depths
                # against the seabed (morvarid_bathy's tests check the chain's flags)
                *("-p", "sonar_spike_rate:=0.0", "-p", "sonar_double_echo_rate:=0.0"),
                *("-p", "sonar_dropout_rate:=0.0"),
            ],
        )

        import rclpy

        node = rclpy.create_node("drivers_sim_test", context=ctx.context)
        ctx.add(node)
        truth = Truth()
        got = {k: [] for k in ("fix", "vel", "time", "heading", "imu", "temp", "diag")}
        depth = {n: [] for n in ("port", "center", "stbd")}
        reliable = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
        # best effort like the publishers, but a deep history: this test's single
        # executor takes one message per spin and must not lose samples while busy
        sd = QoSProfile(
            depth=2000,
            reliability=qos_profile_sensor_data.reliability,
            durability=qos_profile_sensor_data.durability,
        )
        node.create_subscription(Odometry, "sim/ground_truth", truth.add, reliable)
        node.create_subscription(NavSatFix, "gnss/fix", got["fix"].append, sd)
        node.create_subscription(TwistWithCovarianceStamped, "gnss/vel", got["vel"].append, sd)
        node.create_subscription(TimeReference, "gnss/time_reference", got["time"].append, sd)
        node.create_subscription(Imu, "compass/heading", got["heading"].append, sd)
        node.create_subscription(Imu, "imu/data", got["imu"].append, sd)
        node.create_subscription(Temperature, "sonar/water_temperature", got["temp"].append, sd)
        node.create_subscription(DiagnosticArray, "diagnostics", got["diag"].append, 50)
        for n in depth:
            node.create_subscription(Range, f"sonar/{n}/depth", depth[n].append, sd)
        thrust = [
            node.create_publisher(Float64, f"thrusters/{s}/thrust", 10) for s in ("port", "stbd")
        ]

        streams = ("fix", "vel", "heading", "imu")

        def enough() -> bool:
            if not truth.rows or not all(got[k] for k in streams) or not all(depth.values()):
                return False
            # every stream covers MIN_SPAN (and a second) inside what the truth covers,
            # the only part judged (each stream's queue may be behind the others)
            t_lo, t_hi = truth.rows[0][0], truth.rows[-1][0]
            msgs = [got[k] for k in streams] + list(depth.values())
            spans = [
                min(stamp_to_sec(m[-1].header.stamp), t_hi)
                - max(stamp_to_sec(m[0].header.stamp), t_lo)
                for m in msgs
            ]
            return t_hi >= DROPOUT[1] + 6.0 and min(spans) >= MIN_SPAN + 1.0

        end = time.monotonic() + 120
        while time.monotonic() < end and not enough():
            for p in thrust:
                p.publish(Float64(data=60.0))
            ctx.spin_for(0.05)
            dead = [n for n, p in procs.procs.items() if p.poll() is not None]
            assert not dead, "\n".join(procs.log_text(n) for n in dead)
        assert enough(), "not enough data in 120 s"
        node.destroy_node()

    # only the samples the truth covers: this test's executor takes one message per spin
    # and may be behind on sim/ground_truth when collection ends, and the interpolation
    # would hold the last truth row for later samples (a run beside other tests compared
    # fixes with a truth seconds old: 4.9 m along the track, all of it the test's)
    t_lo, t_hi = truth.rows[0][0], truth.rows[-1][0]

    def covered(msgs):
        return [m for m in msgs if t_lo <= stamp_to_sec(m.header.stamp) <= t_hi]

    for k in ("fix", "vel", "time", "heading", "imu"):
        got[k] = covered(got[k])
    for n in depth:
        depth[n] = covered(depth[n])

    # ---- GNSS: position within the error model, GST covariance, velocity, time ----------
    fixes = [f for f in got["fix"] if f.status.status >= 0]
    ts = np.array([stamp_to_sec(f.header.stamp) for f in fixes])
    assert_rate(ts, 5.0, "gnss/fix")
    tr = truth.at(ts)
    enu = np.array([pymap3d.geodetic2enu(f.latitude, f.longitude, 0.0, *DATUM)[:2] for f in fixes])
    err = enu - np.column_stack([tr["x"], tr["y"]])
    sigma = math.hypot(0.7, 0.2)
    print(f"GNSS error E/N: mean {err.mean(axis=0)}, std {err.std(axis=0)}, n {len(err)}")
    assert np.all(np.abs(err.mean(axis=0)) < 0.8)  # bias 0.2 m + white noise / sqrt(n)
    assert np.all(err.std(axis=0) < 1.5 * sigma) and np.all(err.std(axis=0) > 0.5 * 0.7)
    assert np.abs(err).max() < 5 * sigma
    assert tr["x"][-1] > 10.0  # it did sail East
    assert all(
        f.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN for f in fixes[1:]
    )
    assert fixes[-1].position_covariance[0] == pytest.approx(round(sigma, 2) ** 2)

    vts = np.array([stamp_to_sec(v.header.stamp) for v in got["vel"]])
    tv = truth.at(vts)
    ve = tv["u"] * np.cos(tv["psi"]) - tv["v"] * np.sin(tv["psi"])
    vn = tv["u"] * np.sin(tv["psi"]) + tv["v"] * np.cos(tv["psi"])
    vel = np.array([(v.twist.twist.linear.x, v.twist.twist.linear.y) for v in got["vel"]])
    assert_rate(vts, 5.0, "gnss/vel")
    assert np.abs(vel[:, 0] - ve).max() < 0.3 and np.abs(vel[:, 1] - vn).max() < 0.3

    # time_ref is the sentence's UTC = start_epoch + its sim time: on the 5 Hz epoch grid,
    # increasing, and close to the receive stamp (the driver's sim clock, which lags a
    # little behind the simulator's by the /clock delivery latency times the speed-up)
    start_epoch = SimConfig().start_epoch
    utc = np.array([stamp_to_sec(m.time_ref) - start_epoch for m in got["time"]])
    rx = np.array([stamp_to_sec(m.header.stamp) for m in got["time"]])
    assert_rate(rx, 5.0, "gnss/time_reference")
    bad = np.flatnonzero(np.diff(utc) <= 0)
    assert not bad.size, [
        (utc[i - 2 : i + 3].round(3).tolist(), rx[i - 2 : i + 3].round(3).tolist()) for i in bad
    ]
    assert np.abs(utc * 5 - np.round(utc * 5)).max() < 0.06
    # (beside a CPU hog that lag reached 1.66 s of sim time at the run's start; an epoch
    # error - a wrong date, the 18 s of leap seconds - is far larger)
    assert np.abs(utc - rx).max() < 2.5

    # ---- compass: yaw within its noise; data again after the pty came back --------------
    hts = np.array([stamp_to_sec(h.header.stamp) for h in got["heading"]])
    hyaw = np.array([yaw_of(h.orientation) for h in got["heading"]])
    assert hts.min() < DROPOUT[0] - 1.0  # the driver was running when the pty went away
    herr = wrap(hyaw - truth.at(hts)["psi"])
    print(f"compass yaw error std {math.degrees(herr.std()):.2f} deg, n {len(herr)}")
    assert np.abs(herr).max() < math.radians(5 * 0.5 + 0.1)
    assert np.any(hts > DROPOUT[1] + 2.0)  # reconnected
    gap = hts[(hts > DROPOUT[0] + 0.3) & (hts < DROPOUT[1] - 0.3)]
    assert gap.size == 0
    statuses = [s for a in got["diag"] for s in a.status if s.name == "compass: compass"]
    assert any(s.level == b"\x02" for s in statuses)  # reported while gone

    # ---- IMU ----------------------------------------------------------------------------
    its = np.array([stamp_to_sec(m.header.stamp) for m in got["imu"]])
    ti = truth.at(its)
    iyaw = np.array([yaw_of(m.orientation) for m in got["imu"]])
    assert_rate(its, 50.0, "imu/data")
    assert np.abs(wrap(iyaw - ti["psi"])).max() < math.radians(5 * 0.5)
    wz = np.array([m.angular_velocity.z for m in got["imu"]])
    assert np.abs(wz - ti["r"]).max() < 5 * 0.002 + 0.002
    az = np.array([m.linear_acceleration.z for m in got["imu"]])
    assert np.abs(az - 9.80665).max() < 5 * 0.05

    # ---- echo sounders: depth + transducer depth = the seabed under each transducer ----
    cfg = SimConfig()
    seabed = build_models(cfg)[2]
    mounts = {"port": cfg.sonar_port_xy, "center": cfg.sonar_center_xy, "stbd": cfg.sonar_stbd_xy}
    for name, msgs in depth.items():
        dts = np.array([stamp_to_sec(m.header.stamp) for m in msgs])
        assert_rate(dts, 5.0, name)
        td = truth.at(dts)
        want = np.array(
            [
                seabed.depth(*sonar_position(x, y, p, mounts[name]))
                for x, y, p in zip(td["x"], td["y"], td["psi"], strict=True)
            ]
        )
        have = np.array([m.range for m in msgs])
        print(f"sonar {name} depth error std {np.std(have - want):.3f} m, n {len(have)}")
        assert np.abs(have - want).max() < 5 * 0.03 + 0.01, name
    assert got["temp"] and all(abs(t.temperature - 20.0) < 0.11 for t in got["temp"])

    # ---- no sentence of the clean simulated streams was rejected ------------------------
    last = {}
    for a in got["diag"]:
        for s in a.status:
            last[s.name] = {kv.key: kv.value for kv in s.values}
    assert {"gnss: gnss", "imu: imu", "sonar: port", "sonar: center", "sonar: stbd"} <= set(last)
    for name, values in last.items():
        if name.split(":")[0] in ("gnss", "imu", "sonar", "compass"):
            rej = {k: v for k, v in values.items() if k.startswith("rejected_") and v != "0"}
            assert not rej, (name, rej)
