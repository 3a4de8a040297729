"""Synthetic (simulated) survey bags for tests and benchmarks, with known answers.

Not a hull simulation: the true track is prescribed geometry. A boustrophedon plan of
``n_lines`` lines (``morvarid.plan/1``); on each line the true boat runs at ``speed``
with a signed cross-track offset (+ to port of the line direction)

    e_true(s) = offset_k + wobble * sin(2 pi s / wobble_length)

where ``offset_k = -set`` on West->East lines and ``+set`` on East->West lines (a
constant set to the South, the paper's pattern), and turns are half circles between
line ends. The estimate is the truth plus seeded Gaussian noise. Everything written is
labelled ``morvarid.source: simulated``.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass

import numpy as np
from morvarid_common import contract
from morvarid_common.angles import wrap_pi
from morvarid_common.framing import tag_block, with_checksum

from . import bag as bagmod


def survey_plan(
    n_lines: int = 3,
    length: float = 150.0,
    spacing: float = 25.0,
    speed: float = 1.1,
    point_spacing: float = 1.0,
    lead_in: float = 0.0,
) -> dict:
    """A ``morvarid.plan/1`` boustrophedon: line 0 W->E at y = 0, then north by spacing.

    The planner's own (``morvarid_guidance.planner.boustrophedon``).
    """
    from morvarid_guidance.planner import boustrophedon

    return boustrophedon(n_lines, length, spacing, point_spacing, lead_in, speed=speed).to_dict()


@dataclass
class TrueTrack:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    r: np.ndarray
    line: np.ndarray  # line index per sample, -1 in turns
    s: np.ndarray  # along-track distance on the line (nan in turns)
    e: np.ndarray  # true signed cross-track offset (nan in turns)


def true_track(
    plan: dict,
    rate: float = 10.0,
    set_m: float = 2.0,
    wobble: float = 0.3,
    wobble_length: float = 50.0,
    t0: float = 100.0,
) -> TrueTrack:
    """Sample the prescribed true track at ``rate`` Hz from time ``t0`` (s)."""
    v = float(plan["speed"])
    ds = v / rate
    r_turn = float(plan["line_spacing"]) / 2.0
    cols: dict[str, list] = {k: [] for k in ("x", "y", "psi", "r", "line", "s", "e")}

    def add(*vals):
        for k, val in zip(cols, vals, strict=True):
            cols[k].append(val)

    lines = plan["lines"]
    for k, ln in enumerate(lines):
        (sx, sy), (ex, ey) = ln["start"], ln["end"]
        L = math.hypot(ex - sx, ey - sy)
        tx, ty = (ex - sx) / L, (ey - sy) / L
        head = math.atan2(ty, tx)
        off = -set_m if tx > 0 else set_m
        for s in np.arange(0.0, L, ds):
            e = off + wobble * math.sin(2 * math.pi * s / wobble_length)
            add(sx + s * tx - e * ty, sy + s * ty + e * tx, head, 0.0, k, s, e)
        if k == len(lines) - 1:
            break
        # half-circle turn to the next line: left after W->E lines, right after E->W
        sgn = 1.0 if k % 2 == 0 else -1.0
        x_end, y_end = cols["x"][-1], cols["y"][-1]
        n = max(2, int(math.pi * r_turn / ds))
        for i in range(1, n):
            a = math.pi * i / n
            add(x_end + sgn * r_turn * math.sin(a), y_end + r_turn - r_turn * math.cos(a),
                wrap_pi(head + sgn * a), sgn * v / r_turn, -1, math.nan, math.nan)  # fmt: skip
    n = len(cols["x"])
    return TrueTrack(
        t=t0 + np.arange(n) / rate,
        x=np.asarray(cols["x"]),
        y=np.asarray(cols["y"]),
        psi=np.asarray(cols["psi"]),
        u=np.full(n, v),
        r=np.asarray(cols["r"]),
        line=np.asarray(cols["line"], dtype=int),
        s=np.asarray(cols["s"]),
        e=np.asarray(cols["e"]),
    )


# ---------------------------------------------------------------------------------------
# Messages
# ---------------------------------------------------------------------------------------
def _types():
    return bagmod.typestore().types


def _time(t: float):
    sec, nsec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return _types()["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def _header(t: float, frame: str):
    return _types()["std_msgs/msg/Header"](stamp=_time(t), frame_id=frame)


def odometry(t, x, y, psi, u, v, r, frame=contract.MAP_FRAME, child=contract.BASE_FRAME):
    T = _types()
    q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(psi / 2), w=math.cos(psi / 2))
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0), orientation=q
    )
    twist = T["geometry_msgs/msg/Twist"](
        linear=T["geometry_msgs/msg/Vector3"](x=float(u), y=float(v), z=0.0),
        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(r)),
    )
    return T["nav_msgs/msg/Odometry"](
        header=_header(t, frame),
        child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def ser(msg, msgtype: str) -> bytes:
    return bagmod.serialize(msg, msgtype)


def string_msg(text: str) -> bytes:
    return ser(_types()["std_msgs/msg/String"](data=text), "std_msgs/msg/String")


def float64_msg(value: float) -> bytes:
    return ser(_types()["std_msgs/msg/Float64"](data=float(value)), "std_msgs/msg/Float64")


def path_msg(plan: dict, t: float) -> bytes:
    T = _types()
    poses = []
    for x, y in plan["points"]:
        poses.append(
            T["geometry_msgs/msg/PoseStamped"](
                header=_header(t, contract.MAP_FRAME),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
            )
        )
    return ser(
        T["nav_msgs/msg/Path"](header=_header(t, contract.MAP_FRAME), poses=poses),
        "nav_msgs/msg/Path",
    )


def wrench_msg(t: float, tau_u: float, tau_r: float) -> bytes:
    T = _types()
    V = T["geometry_msgs/msg/Vector3"]
    w = T["geometry_msgs/msg/Wrench"](
        force=V(x=tau_u, y=0.0, z=0.0), torque=V(x=0.0, y=0.0, z=tau_r)
    )
    return ser(
        T["geometry_msgs/msg/WrenchStamped"](header=_header(t, contract.BASE_FRAME), wrench=w),
        "geometry_msgs/msg/WrenchStamped",
    )


def nmea(body: str) -> str:
    """``$body*hh`` with the NMEA checksum (XOR of the characters of ``body``)."""
    return with_checksum(body)


def restamp(template: bytes, t: float) -> bytes:
    """A copy of a serialised header-first message with its stamp set to ``t``.

    CDR (little endian): 4 bytes encapsulation, then Header.stamp sec (int32) and
    nanosec (uint32). Only for making bulk synthetic data quickly.
    """
    sec, nsec = divmod(int(round(t * 1e9)), 1_000_000_000)
    out = bytearray(template)
    struct.pack_into("<iI", out, 4, sec, nsec)
    return bytes(out)


QOS = {
    "latched": [bagmod.qos_dict("reliable", "transient_local", depth=1)],
    "reliable": [bagmod.qos_dict("reliable", "volatile", depth=10)],
    "sensor": [bagmod.qos_dict("best_effort", "volatile", depth=5)],
}


def write_survey_bag(
    path,
    n_lines: int = 3,
    length: float = 150.0,
    spacing: float = 25.0,
    speed: float = 1.1,
    rate: float = 10.0,
    set_m: float = 2.0,
    wobble: float = 0.3,
    noise: float = 0.05,
    seed: int = 1,
    truth: bool = True,
    plan_topic: bool = True,
    thrust: tuple[float, float] = (60.0, 60.0),
    sensors: bool = False,
    label: bool = True,
    namespace: str = "",
    gaps: list | None = None,
) -> dict:
    """Write a simulated survey bag; returns the plan, true track and estimate arrays.

    With ``sensors`` the bag also carries the sensor and raw-sentence topics at the
    contract's rates (50 Hz IMU, 5 Hz GNSS, 10 Hz compass, 5 Hz sonars), for the
    replay tests and the one-hour benchmark. ``gaps`` (the guidance's skipped stretches,
    ``{"line", "start_m", "end_m"}``) adds ``guidance/progress`` at 1 Hz, the last one
    carrying them (the ones before none).
    """
    rng = np.random.default_rng(seed)
    plan = survey_plan(n_lines, length, spacing, speed)
    tr = true_track(plan, rate=rate, set_m=set_m, wobble=wobble)
    n = tr.t.size
    ex = tr.x + rng.normal(0.0, noise, n)
    ey = tr.y + rng.normal(0.0, noise, n)
    epsi = wrap_pi(tr.psi + rng.normal(0.0, 0.01, n))
    ns = namespace.rstrip("/")

    def tn(rel: str) -> str:
        return f"{ns}/{rel}" if ns else f"/{rel}"

    custom = {bagmod.SOURCE_KEY: "simulated", "morvarid.generator": "synthetic"} if label else {}
    events: list[tuple[int, str, bytes]] = []

    def ev(t: float, topic: str, data: bytes) -> None:
        events.append((int(round(t * 1e9)), topic, data))

    t_start = tr.t[0] - 1.0
    topics = [
        (tn(contract.ODOMETRY), "nav_msgs/msg/Odometry", QOS["reliable"]),
        (tn(contract.MISSION_PATH), "nav_msgs/msg/Path", QOS["latched"]),
        (tn(contract.THRUSTER_PORT), "std_msgs/msg/Float64", QOS["reliable"]),
        (tn(contract.THRUSTER_STBD), "std_msgs/msg/Float64", QOS["reliable"]),
        (tn(contract.GUIDANCE_CMD_WRENCH), "geometry_msgs/msg/WrenchStamped", QOS["reliable"]),
    ]
    if plan_topic:
        topics.append((tn(contract.MISSION_PLAN), "std_msgs/msg/String", QOS["latched"]))
        ev(t_start, tn(contract.MISSION_PLAN), string_msg(json.dumps(plan)))
    ev(t_start, tn(contract.MISSION_PATH), path_msg(plan, t_start))
    if truth:
        topics.append((tn(contract.SIM_GROUND_TRUTH), "nav_msgs/msg/Odometry", QOS["reliable"]))
    for i in range(n):
        t = float(tr.t[i])
        ev(t, tn(contract.ODOMETRY), ser(
            odometry(t, ex[i], ey[i], epsi[i], tr.u[i], 0.0, tr.r[i]), "nav_msgs/msg/Odometry"
        ))  # fmt: skip
        if truth:
            ev(t + 0.001, tn(contract.SIM_GROUND_TRUTH), ser(
                odometry(t, tr.x[i], tr.y[i], tr.psi[i], tr.u[i], 0.0, tr.r[i]),
                "nav_msgs/msg/Odometry",
            ))  # fmt: skip
        if i % 2 == 0:
            tp, ts = thrust
            if tr.line[i] < 0:  # in a turn: the inner thruster slows (eq 4 yaw moment)
                tp, ts = (tp - 20, ts + 20) if tr.r[i] > 0 else (tp + 20, ts - 20)
            ev(t + 0.002, tn(contract.THRUSTER_PORT), float64_msg(tp))
            ev(t + 0.002, tn(contract.THRUSTER_STBD), float64_msg(ts))
            ev(t + 0.002, tn(contract.GUIDANCE_CMD_WRENCH), wrench_msg(t, tp + ts, (ts - tp) * 0.6))
    if gaps is not None:
        topics.append((tn(contract.GUIDANCE_PROGRESS), "std_msgs/msg/String", QOS["reliable"]))
        times = tr.t[:: max(1, int(round(rate)))]
        for k, t in enumerate(times):
            last = k == len(times) - 1
            text = json.dumps({"state": "running", "gaps": list(gaps) if last else [], "t": t})
            ev(float(t) + 0.003, tn(contract.GUIDANCE_PROGRESS), string_msg(text))
    if sensors:
        topics += _sensor_events(tr, ev, tn, rng)
    events.sort(key=lambda e: e[0])
    with bagmod.BagWriter(path, custom_data=custom) as w:
        for name, msgtype, qos in topics:
            w.add_topic(name, msgtype, qos)
        for t_ns, topic, data in events:
            w.write(topic, t_ns, data)
    return {"plan": plan, "truth": tr, "est_x": ex, "est_y": ey, "est_psi": epsi,
            "messages": len(events)}  # fmt: skip


def _sensor_events(tr: TrueTrack, ev, tn, rng) -> list:
    """Sensor and raw sentence topics at the contract's rates (bulk, restamped)."""
    T = _types()
    t0, t1 = float(tr.t[0]), float(tr.t[-1])
    imu = T["sensor_msgs/msg/Imu"](
        header=_header(0.0, contract.BASE_FRAME),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )
    imu_b = ser(imu, "sensor_msgs/msg/Imu")
    fix = T["sensor_msgs/msg/NavSatFix"](
        header=_header(0.0, "gnss"),
        status=T["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
        latitude=contract.DEFAULT_DATUM[0], longitude=contract.DEFAULT_DATUM[1],
        altitude=contract.DEFAULT_DATUM[2],
        position_covariance=np.zeros(9), position_covariance_type=2,
    )  # fmt: skip
    fix_b = ser(fix, "sensor_msgs/msg/NavSatFix")
    vel = T["geometry_msgs/msg/TwistWithCovarianceStamped"](
        header=_header(0.0, "gnss"),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](
                linear=T["geometry_msgs/msg/Vector3"](x=1.1, y=0.0, z=0.0),
                angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            ),
            covariance=np.zeros(36),
        ),
    )
    vel_b = ser(vel, "geometry_msgs/msg/TwistWithCovarianceStamped")
    rng_msg = T["sensor_msgs/msg/Range"](
        header=_header(0.0, "sonar"), radiation_type=0, field_of_view=0.2,
        min_range=0.3, max_range=100.0, range=12.0, variance=0.0,
    )  # fmt: skip
    range_b = ser(rng_msg, "sensor_msgs/msg/Range")
    gga = string_msg(nmea("GPGGA,120000.00,3651.38706,N,05322.14000,E,1,12,0.8,0.0,M,-20.0,M,,"))
    hdt = string_msg(nmea("HCHDT,90.0,T"))
    vnymr = string_msg(nmea(
        "VNYMR,+090.000,+000.000,+000.000,+0.2000,+0.0000,+0.4000,+00.000,+00.000,"
        "-09.810,+0.00000,+0.00000,+0.00000"
    ))  # fmt: skip
    dbt = {side: string_msg(tag_block(side) + nmea("SDDBT,39.4,f,12.0,M,6.6,F"))
           for side in ("port", "center", "stbd")}  # fmt: skip
    for t in np.arange(t0, t1, 1 / 50):
        ev(t, tn(contract.IMU_DATA), restamp(imu_b, t))
        ev(t, tn(contract.IMU_RAW), vnymr)
    for t in np.arange(t0, t1, 1 / 10):
        ev(t, tn(contract.COMPASS_NMEA), hdt)
    for t in np.arange(t0, t1, 1 / 5):
        ev(t, tn(contract.GNSS_FIX), restamp(fix_b, t))
        ev(t, tn(contract.GNSS_VEL), restamp(vel_b, t))
        for _ in range(4):
            ev(t, tn(contract.GNSS_NMEA), gga)
        for side in ("port", "center", "stbd"):
            ev(t, tn(f"sonar/{side}/depth"), restamp(range_b, t))
            ev(t, tn(contract.SONAR_NMEA), dbt[side])
    del rng
    return [
        (tn(contract.IMU_DATA), "sensor_msgs/msg/Imu", QOS["sensor"]),
        (tn(contract.IMU_RAW), "std_msgs/msg/String", QOS["reliable"]),
        (tn(contract.COMPASS_NMEA), "std_msgs/msg/String", QOS["reliable"]),
        (tn(contract.GNSS_FIX), "sensor_msgs/msg/NavSatFix", QOS["sensor"]),
        (tn(contract.GNSS_VEL), "geometry_msgs/msg/TwistWithCovarianceStamped", QOS["sensor"]),
        (tn(contract.GNSS_NMEA), "std_msgs/msg/String", QOS["reliable"]),
        (tn(contract.SONAR_DEPTH["port"]), "sensor_msgs/msg/Range", QOS["sensor"]),
        (tn(contract.SONAR_DEPTH["center"]), "sensor_msgs/msg/Range", QOS["sensor"]),
        (tn(contract.SONAR_DEPTH["stbd"]), "sensor_msgs/msg/Range", QOS["sensor"]),
        (tn(contract.SONAR_NMEA), "std_msgs/msg/String", QOS["reliable"]),
    ]
