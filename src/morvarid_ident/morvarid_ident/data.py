"""What identification reads from a bag: states and thrust commands on one time grid.

``read_bag(path)`` takes the states from the simulator's truth topic when the bag has
one (``source="auto"``, a simulated bag) or else from the EKF's odometry, and the
thrust commands of the two thrusters (the mixer's output, N). Both are put on a uniform
grid at ``rate`` Hz: states interpolated (yaw unwrapped first), the command of step k
(held from t_k to t_{k+1}) the last one recorded before t_{k+1}. The actual thrust is
the command through the thruster model (deadband, saturation, first-order lag:
``morvarid_model.thrusters``), its exact mean over each step (``actual_thrust``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from morvarid_bag.bag import BagReader
from morvarid_common import contract
from morvarid_common.angles import yaw_from_quaternion
from morvarid_model.thrusters import THRUSTERS_150N, ThrusterParams, Thrusters


@dataclass
class Series:
    """States and commands on a uniform grid (row k at t[k]; cmd[k] held to t[k+1])."""

    t: np.ndarray  # (n,) s
    states: np.ndarray  # (n, 6) [x, y, psi (unwrapped), u, v, r]
    cmd: np.ndarray  # (n, 2) [port, stbd] commands, N
    source: str  # the topic the states came from
    simulated: bool
    name: str = ""
    # the recorded commands as they came, (m, 3) [t, port, stbd] (each the latest of its
    # side at t): ``series_thrust`` steps the thruster lag through them exactly
    events: np.ndarray | None = None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def _odometry_rows(reader: BagReader, topic: str):
    rows = []
    for _, t_ns, raw in reader.messages([topic]):
        m = reader.decode(topic, raw)
        p, q = m.pose.pose.position, m.pose.pose.orientation
        tw = m.twist.twist
        stamp = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        t = stamp if stamp > 0 else t_ns * 1e-9
        rows.append(
            (t, p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w), tw.linear.x, tw.linear.y,
             tw.angular.z)
        )  # fmt: skip
    return np.array(rows, dtype=float).reshape(-1, 7)


def _float_rows(reader: BagReader, topic: str):
    rows = [
        (t_ns * 1e-9, reader.decode(topic, raw).data) for _, t_ns, raw in reader.messages([topic])
    ]
    return np.array(rows, dtype=float).reshape(-1, 2)


def read_bag(path, source: str = "auto", rate: float = 10.0) -> Series:
    """States and thrust commands of a bag on a ``rate`` Hz grid (see the module text).

    ``source``: ``auto`` (truth if recorded, else odometry), ``truth`` or ``odometry``.
    Raises ValueError when the bag lacks the topics (a clear message, not a crash).
    """
    with BagReader(path) as reader:
        truth = reader.find(contract.SIM_GROUND_TRUTH)
        odom = reader.find(contract.ODOMETRY)
        if source == "truth" or (source == "auto" and truth):
            topic = truth
        elif source in ("auto", "odometry"):
            topic = odom
        else:
            raise ValueError(f"source must be auto, truth or odometry, got {source!r}")
        if topic is None:
            raise ValueError(f"{path}: no {source} states (odometry or sim truth) recorded")
        port, stbd = reader.find(contract.THRUSTER_PORT), reader.find(contract.THRUSTER_STBD)
        if port is None or stbd is None:
            raise ValueError(f"{path}: no thruster commands ({contract.THRUSTER_PORT}) recorded")
        od = _odometry_rows(reader, topic)
        cp, cs = _float_rows(reader, port), _float_rows(reader, stbd)
        simulated = reader.simulated
    if len(od) < 20 or len(cp) < 2 or len(cs) < 2:
        raise ValueError(f"{path}: too few messages ({len(od)} states, {len(cp)} commands)")
    od = od[np.argsort(od[:, 0], kind="stable")]
    od[:, 3] = np.unwrap(od[:, 3])
    # the grid starts at the first state with a command held after it (k's command is
    # the last one recorded before t_{k+1})
    first = np.flatnonzero(od[:, 0] + 1.0 / rate > max(cp[0, 0], cs[0, 0]))
    if len(first) == 0:
        raise ValueError(f"{path}: no states after the first thrust command")
    t0 = od[first[0], 0]
    n = int(math.floor((od[-1, 0] - t0) * rate)) + 1
    t = t0 + np.arange(n) / rate
    states = np.column_stack([np.interp(t, od[:, 0], od[:, j]) for j in range(1, 7)])
    nxt = t + 1.0 / rate

    def held(c):
        i = np.searchsorted(c[:, 0], nxt, side="left") - 1
        return c[np.clip(i, 0, len(c) - 1), 1]

    cmd = np.column_stack([held(cp), held(cs)])
    te = np.union1d(cp[:, 0], cs[:, 0])

    def latest(c):
        return c[np.clip(np.searchsorted(c[:, 0], te, side="right") - 1, 0, len(c) - 1), 1]

    events = np.column_stack([te, latest(cp), latest(cs)])
    return Series(t, states, cmd, topic, simulated, str(path), events)


def actual_thrust(cmd: np.ndarray, dt: float, thrusters: ThrusterParams = THRUSTERS_150N):
    """Mean actual thrust (n, 2) over each step of commands ``cmd`` (gains 1: the fit's)."""
    th = Thrusters(replace(thrusters, gain_port=1.0, gain_stbd=1.0, misalignment=0.0))
    out = np.empty_like(cmd, dtype=float)
    for k, (p, s) in enumerate(cmd):
        th.step(float(p), float(s), dt)
        out[k] = th.mean_port, th.mean_stbd
    return out


def series_thrust(series: Series, thrusters: ThrusterParams = THRUSTERS_150N) -> np.ndarray:
    """Mean actual thrust (n, 2) over each grid step of a series (gains 1).

    With the recorded command events, the lag is stepped through each command from its
    own log time (a command held from its arrival until the next, however they fall on
    the grid: the mixer publishes at 20-50 Hz on a 10 Hz grid); before the first event
    the first command. Without events (a hand-made series): ``actual_thrust`` of the
    grid's held commands.
    """
    ev = series.events
    if ev is None or len(ev) == 0:
        return actual_thrust(series.cmd, series.dt, thrusters)
    th = Thrusters(replace(thrusters, gain_port=1.0, gain_stbd=1.0, misalignment=0.0))
    t = series.t
    out = np.empty((len(t), 2))
    j = max(0, int(np.searchsorted(ev[:, 0], t[0], side="right")) - 1)
    for k in range(len(t)):
        a, b = t[k], t[k] + series.dt
        acc_p = acc_s = 0.0
        while a < b - 1e-12:
            while j + 1 < len(ev) and ev[j + 1, 0] <= a + 1e-12:
                j += 1  # ev[j]: the latest command at or before a
            e = min(b, ev[j + 1, 0]) if j + 1 < len(ev) else b
            th.step(float(ev[j, 1]), float(ev[j, 2]), e - a)
            acc_p += th.mean_port * (e - a)
            acc_s += th.mean_stbd * (e - a)
            a = e
        out[k] = acc_p / series.dt, acc_s / series.dt
    return out


def smoothed(series: Series, seconds: float) -> Series:
    """The series with its states through a cubic Savitzky-Golay filter ``seconds`` long
    (for the EKF's odometry: each output-error segment starts from one recorded state,
    and white noise on it biases the fit; the truth topic needs none)."""
    from scipy.signal import savgol_filter

    w = int(round(seconds / series.dt)) // 2 * 2 + 1
    if seconds <= 0 or w < 5 or len(series.t) <= w:
        return series
    return replace(series, states=savgol_filter(series.states, w, 3, axis=0))
