"""Asynchronous event handling around ``filter.HullEkf`` (pure, no rclpy).

``Estimator.process(event)`` takes one timestamped ``GnssFix``, ``GnssVelocity``,
``Heading``, ``ImuSample`` or ``ThrustCommand`` and returns what happened to it. It adds
to the synchronous filter: initialisation from the first fix and heading, out-of-order
events folded in by rewinding and re-filtering within ``history_s``, gating counts and
re-initialisation after repeated rejected fixes, and time-outs. The rules in full:
docs/design/ekf.md (estimator.py).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from morvarid_common.angles import wrap_pi

from .config import EkfConfig
from .filter import HullEkf, UpdateResult
from .model import PSI, R, U, V

SENSORS = ("gnss", "gnss_vel", "compass", "imu")


class GnssFix(NamedTuple):
    """GNSS position in map ENU (m); ``cov`` 2x2 ENU covariance (receiver total) or None."""

    t: float
    e: float
    n: float
    cov: np.ndarray | None = None


class GnssVelocity(NamedTuple):
    """GNSS velocity over ground, ENU (m/s); ``cov`` 2x2 or None."""

    t: float
    ve: float
    vn: float
    cov: np.ndarray | None = None


class Heading(NamedTuple):
    """Compass yaw, rad ENU (0 = East, CCW+); ``var`` rad^2 or None."""

    t: float
    yaw: float
    var: float | None = None


class ImuSample(NamedTuple):
    """IMU yaw rate (rad/s, FLU z) and horizontal specific force (m/s^2, FLU) or None."""

    t: float
    yaw_rate: float
    ax: float | None = None
    ay: float | None = None
    var_rate: float | None = None
    var_accel: float | None = None


class ThrustCommand(NamedTuple):
    """Thrust commands (N) per side, effective from ``t``."""

    t: float
    port: float
    stbd: float


_KIND = {
    GnssFix: "gnss",
    GnssVelocity: "gnss_vel",
    Heading: "compass",
    ImuSample: "imu",
    ThrustCommand: "thrust",
}

# outcome codes
ACCEPTED, REJECTED, REINIT, SKIPPED, STORED, INITIALIZED = (
    "accepted",
    "rejected",
    "reinit",
    "skipped",
    "stored",
    "initialized",
)
OUT_OF_ORDER_REJECTED, BAD_INPUT = "out_of_order_rejected", "bad_input"
COURSE = "course over ground"  # init_source of a start without a compass


@dataclass
class SensorStats:
    """Counters and innovation statistics of one sensor (see the module docstring)."""

    received: int = 0
    updates: int = 0
    rejections: int = 0
    reinits: int = 0
    bad_input: int = 0
    last_stamp: float | None = None
    last_nis: float = float("nan")
    mean_nis: float = float("nan")
    dof: int = 0

    def note(self, res: UpdateResult, alpha: float = 0.05) -> None:
        self.last_nis = res.nis
        self.dof = res.dof
        if res.accepted:
            if math.isnan(self.mean_nis):
                self.mean_nis = res.nis
            else:
                self.mean_nis += alpha * (res.nis - self.mean_nis)


class _Entry:
    __slots__ = ("t", "seq", "event", "snap", "outcome")

    def __init__(self, t, seq, event, snap, outcome):
        self.t = t
        self.seq = seq
        self.event = event
        self.snap = snap
        self.outcome = outcome


def _finite(ev) -> bool:
    for v in ev:
        if v is None:
            continue
        if isinstance(v, np.ndarray):
            if not np.all(np.isfinite(v)):
                return False
        elif not math.isfinite(v):
            return False
    return True


class Estimator:
    """Event-driven EKF: initialisation, out-of-order re-filtering, gating, statistics."""

    def __init__(self, cfg: EkfConfig | None = None):
        self.cfg = cfg or EkfConfig()
        self.ekf = HullEkf(self.cfg)
        self.layout = self.ekf.layout
        self.stats = {s: SensorStats() for s in SENSORS}
        self.out_of_order_refiltered = 0
        self.out_of_order_rejected = 0
        self.resets = 0
        self.inits = 0
        self.init_source = ""  # what the last start took its heading from
        self._seq = 0
        self._clear()

    # ------------------------------------------------------------------ state
    def _clear(self) -> None:
        self.ekf.t = None
        self._log: list[_Entry] = []
        self._times: list[float] = []
        self._consec = {"gnss": 0, "compass": 0}
        self._last_cmd_t: float | None = None
        self._cmd = (0.0, 0.0)
        self._latest: dict[str, tuple] = {}
        self._pending_fix: GnssFix | None = None
        self._courses: list[tuple[float, float]] = []  # (t, course) before the start
        self._anchor: GnssFix | None = None  # the fix the next track course starts at

    def reset(self) -> None:
        """Back to uninitialised (the next fix and heading start the filter again)."""
        self._clear()
        self.ekf.thrusters.reset()
        self.resets += 1

    @property
    def initialized(self) -> bool:
        return self.ekf.t is not None

    @property
    def t(self) -> float | None:
        return self.ekf.t

    @property
    def x(self) -> np.ndarray:
        return self.ekf.x

    @property
    def P(self) -> np.ndarray:
        return self.ekf.P

    @property
    def pd_repairs(self) -> int:
        return self.ekf.pd_repairs

    def _snap(self) -> tuple:
        return (
            self.ekf.snapshot(),
            dict(self._consec),
            self._last_cmd_t,
            self._cmd,
            dict(self._latest),
        )

    def _restore(self, snap: tuple) -> None:
        ekf_snap, consec, last_cmd_t, cmd, latest = snap
        self.ekf.restore(ekf_snap)
        self._consec = dict(consec)
        self._last_cmd_t = last_cmd_t
        self._cmd = cmd
        self._latest = dict(latest)

    # ------------------------------------------------------------------ public
    def process(self, ev) -> str:
        """Apply one event; returns its outcome code (accepted, rejected, ...)."""
        kind = _KIND.get(type(ev))
        if kind is None:
            raise TypeError(f"unknown event type {type(ev).__name__}")
        st = self.stats.get(kind)
        if not _finite(ev):
            if st is not None:
                st.bad_input += 1
            return BAD_INPUT
        t = float(ev.t)
        if st is not None:
            st.received += 1
            if st.last_stamp is None or t > st.last_stamp:
                st.last_stamp = t
        if not self.initialized:
            return self._pre_init(ev, kind)
        if t >= self.ekf.t:
            outcome = self._apply(ev, kind)
            self._count(outcome, +1)
            self._append(t, ev, outcome)
            return outcome[1]
        return self._out_of_order(ev, kind, t)

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(x, P, t') predicted to ``t`` without changing the filter (t' = max(t, filter t))."""
        if not self.initialized:
            raise RuntimeError("estimator not initialised")
        if t <= self.ekf.t:
            return self.ekf.x.copy(), self.ekf.P.copy(), self.ekf.t
        snap = self._snap()
        self._advance(t)
        out = (self.ekf.x.copy(), self.ekf.P.copy(), t)
        self._restore(snap)
        return out

    def thrust_stale(self, now: float) -> bool:
        return self._last_cmd_t is None or now - self._last_cmd_t > self.cfg.thrust_timeout

    def sensor_ages(self, now: float) -> dict[str, float]:
        """Seconds since the newest stamp of each sensor (inf if never seen)."""
        out = {}
        for s, st in self.stats.items():
            out[s] = math.inf if st.last_stamp is None else now - st.last_stamp
        out["thrust"] = math.inf if self._last_cmd_t is None else now - self._last_cmd_t
        return out

    def stale_sensors(self, now: float) -> list[str]:
        cfg = self.cfg
        limits = {
            "gnss": cfg.gnss_timeout,
            "gnss_vel": cfg.gnss_vel_timeout,
            "compass": cfg.compass_timeout,
            "imu": cfg.imu_timeout,
        }
        ages = self.sensor_ages(now)
        return [s for s, lim in limits.items() if ages[s] > lim]

    # ------------------------------------------------------------------ init
    def _pre_init(self, ev, kind: str) -> str:
        if kind == "thrust":
            self._cmd = (float(ev.port), float(ev.stbd))
            self._last_cmd_t = float(ev.t)
            return STORED
        if kind == "gnss":
            head = self._latest.get("compass")
            if head is not None and abs(head.t - ev.t) <= self.cfg.init_sync_s:
                return self._initialize(ev, head)
            head = self._course_heading(ev)
            if head is not None:
                return self._initialize(ev, head, COURSE)
            self._pending_fix = ev
            return STORED
        if kind == "gnss_vel" and math.hypot(ev.ve, ev.vn) >= self.cfg.init_cog_min_speed:
            self._courses.append((float(ev.t), math.atan2(ev.vn, ev.ve)))
        self._latest[kind] = ev
        if kind == "compass":
            fix = self._pending_fix
            if fix is not None and abs(fix.t - ev.t) <= self.cfg.init_sync_s:
                return self._initialize(fix, ev)
        return STORED

    def _course_heading(self, fix: GnssFix) -> Heading | None:
        """A start heading from the course over ground (no compass ever received): the
        circular mean of the last ``init_cog_samples`` courses (gnss/vel at speed, and
        the track between fixes ``init_cog_distance`` apart) when they agree; its
        variance ``init_cog_sigma_deg``^2 says the heading is a guess (course is not
        heading: drift, leeway, current). docs/design/ekf.md (start from the course)."""
        cfg = self.cfg
        if not cfg.init_heading_from_cog or self.stats["compass"].received:
            return None
        a = self._anchor
        if a is None or fix.t <= a.t:
            self._anchor = fix
        else:
            d = math.hypot(fix.e - a.e, fix.n - a.n)
            if d >= cfg.init_cog_distance:
                if d / (fix.t - a.t) >= cfg.init_cog_min_speed:
                    self._courses.append((float(fix.t), math.atan2(fix.n - a.n, fix.e - a.e)))
                self._anchor = fix
        recent = [c for tc, c in self._courses if 0.0 <= fix.t - tc <= cfg.init_cog_window_s]
        self._courses = self._courses[-4 * cfg.init_cog_samples :]
        if len(recent) < cfg.init_cog_samples:
            return None
        last = recent[-cfg.init_cog_samples :]
        mean = math.atan2(sum(math.sin(c) for c in last), sum(math.cos(c) for c in last))
        if max(abs(wrap_pi(c - mean)) for c in last) > math.radians(cfg.init_cog_spread_deg):
            return None
        return Heading(float(fix.t), mean, math.radians(cfg.init_cog_sigma_deg) ** 2)

    def _initialize(self, fix: GnssFix, head: Heading, source: str = "compass") -> str:
        cfg, ekf = self.cfg, self.ekf
        self.init_source = source
        x, P = ekf.default_prior()
        t0 = float(fix.t)
        var_h = cfg.compass_sigma**2 if head.var is None else head.var
        x[PSI] = wrap_pi(head.yaw)
        P[PSI, PSI] = var_h + (cfg.init_yaw_rate_sigma * (head.t - t0)) ** 2
        vel = self._latest.get("gnss_vel")
        if vel is not None and abs(vel.t - t0) <= cfg.init_sync_s:
            c, s = math.cos(x[PSI]), math.sin(x[PSI])
            x[U] = c * vel.ve + s * vel.vn
            x[V] = -s * vel.ve + c * vel.vn
            var_v = cfg.gnss_vel_sigma**2 if vel.cov is None else float(np.max(np.diag(vel.cov)))
            speed2 = vel.ve**2 + vel.vn**2
            var = var_v + speed2 * P[PSI, PSI] + (0.2 * (vel.t - t0)) ** 2
            P[U, U] = P[V, V] = var
        imu = self._latest.get("imu")
        if imu is not None and abs(imu.t - t0) <= cfg.init_sync_s:
            x[R] = imu.yaw_rate
            var_r = cfg.gyro_sigma**2 if imu.var_rate is None else imu.var_rate
            P[R, R] = var_r + (0.05 * (imu.t - t0)) ** 2
        x[0], x[1] = fix.e, fix.n
        ekf.initialize(t0, x, P)
        ekf.thrusters.reset(*ekf.thrusters.target(*self._cmd))
        ekf.set_command(*self._cmd)
        res = ekf.update_gnss_position(fix.e, fix.n, fix.cov)
        st = self.stats["gnss"]
        st.note(res)
        st.updates += 1
        self.inits += 1
        self._pending_fix = None
        self._latest = {}
        self._courses, self._anchor = [], None
        self._log = []
        self._times = []
        self._append(t0, fix, ("gnss", INITIALIZED))
        return INITIALIZED

    # ------------------------------------------------------------------ in order
    def _advance(self, t: float) -> None:
        """Predict to t, stopping the thrusters at the command time-out on the way."""
        ekf = self.ekf
        if self._cmd != (0.0, 0.0) and self._last_cmd_t is not None:
            t_stop = self._last_cmd_t + self.cfg.thrust_timeout
            if t_stop < t:
                if t_stop > ekf.t:
                    ekf.predict(t_stop)
                self._cmd = (0.0, 0.0)
                ekf.set_command(0.0, 0.0)
        ekf.predict(t)

    def _apply(self, ev, kind: str):
        """Process an event at t >= filter time; returns (sensor, code) for the log."""
        self._advance(float(ev.t))
        ekf, cfg = self.ekf, self.cfg
        if kind == "thrust":
            self._cmd = (float(ev.port), float(ev.stbd))
            self._last_cmd_t = float(ev.t)
            ekf.set_command(*self._cmd)
            return (None, ACCEPTED)
        if cfg.stacked_h_paper and kind != "gnss":
            self._latest[kind] = ev
            return (kind, STORED)
        if kind == "gnss":
            if cfg.stacked_h_paper:
                res = self._stacked(ev)
            else:
                res = ekf.update_gnss_position(ev.e, ev.n, ev.cov)
            return self._gated(kind, res, ev)
        if kind == "compass":
            return self._gated(kind, ekf.update_heading(ev.yaw, ev.var), ev)
        if kind == "gnss_vel":
            if math.hypot(ev.ve, ev.vn) < cfg.gnss_vel_min_speed:
                return (kind, SKIPPED)
            out = self._gated(kind, ekf.update_gnss_velocity(ev.ve, ev.vn, ev.cov), ev)
            if (
                cfg.cog_heading_sigma_deg > 0
                and self.init_source == COURSE
                and not self.stats["compass"].received
                and math.hypot(ev.ve, ev.vn) >= cfg.init_cog_min_speed
            ):  # still no compass: the course holds the heading, loosely
                ekf.update_heading(
                    math.atan2(ev.vn, ev.ve), math.radians(cfg.cog_heading_sigma_deg) ** 2
                )
            return out
        res = ekf.update_imu(ev.yaw_rate, ev.ax, ev.ay, ev.var_rate, ev.var_accel)
        return self._gated(kind, res, ev)

    def _gated(self, kind: str, res: UpdateResult, ev):
        self.stats[kind].note(res)
        if res.accepted:
            if kind in self._consec:
                self._consec[kind] = 0
            return (kind, ACCEPTED)
        if kind in self._consec:
            self._consec[kind] += 1
            limit = self.cfg.gnss_reinit_after if kind == "gnss" else self.cfg.compass_reinit_after
            if self._consec[kind] >= limit:
                self._consec[kind] = 0
                if kind == "gnss":
                    self.ekf.reset_position(ev.e, ev.n)
                    self.ekf.update_gnss_position(ev.e, ev.n, ev.cov)
                else:
                    self.ekf.reset_heading(ev.yaw)
                    self.ekf.update_heading(ev.yaw, ev.var)
                return (kind, REINIT)
        return (kind, REJECTED)

    def _stacked(self, fix: GnssFix) -> UpdateResult:
        """Paper eq 9 stacked update with the latest heading, GNSS velocity and gyro."""
        cfg, ekf = self.cfg, self.ekf
        head = self._latest.get("compass")
        vel = self._latest.get("gnss_vel")
        imu = self._latest.get("imu")
        sync = cfg.init_sync_s
        if any(m is None or abs(m.t - fix.t) > sync for m in (head, vel, imu)):
            return ekf.update_gnss_position(fix.e, fix.n, fix.cov)
        c, s = math.cos(head.yaw), math.sin(head.yaw)
        u_m = c * vel.ve + s * vel.vn
        v_m = -s * vel.ve + c * vel.vn
        if vel.cov is None:
            var = cfg.gnss_vel_sigma**2
            cov_v = np.array([[var, 0.0], [0.0, var]])
        else:
            cov_v = np.asarray(vel.cov, dtype=float).reshape(2, 2)
        rot = np.array([[c, s], [-s, c]])
        R_base = np.zeros((6, 6))
        R_base[0:2, 0:2] = ekf.gnss_white_cov(fix.cov)
        R_base[2, 2] = cfg.compass_sigma**2 if head.var is None else head.var
        R_base[3:5, 3:5] = rot @ cov_v @ rot.T
        R_base[5, 5] = cfg.gyro_sigma**2 if imu.var_rate is None else imu.var_rate
        return ekf.update_stacked(fix.e, fix.n, head.yaw, u_m, v_m, imu.yaw_rate, R_base)

    # ------------------------------------------------------------------ history
    def _count(self, outcome, sign: int) -> None:
        sensor, code = outcome
        if sensor is None or sensor not in self.stats:
            return
        st = self.stats[sensor]
        if code == ACCEPTED:
            st.updates += sign
        elif code == REJECTED:
            st.rejections += sign
        elif code == REINIT:
            st.rejections += sign
            st.reinits += sign

    def _append(self, t: float, ev, outcome) -> None:
        self._seq += 1
        self._log.append(_Entry(t, self._seq, ev, self._snap(), outcome))
        self._times.append(t)
        # keep the newest entry at or before (newest - history_s) as the rewind base
        horizon = t - self.cfg.history_s
        k = bisect.bisect_right(self._times, horizon) - 1
        if k > 0:
            del self._log[:k]
            del self._times[:k]

    def _out_of_order(self, ev, kind: str, t: float) -> str:
        log, times = self._log, self._times
        newest = times[-1]
        i = bisect.bisect_right(times, t) - 1  # last entry with time <= t
        if i < 0 or t < newest - self.cfg.history_s:
            self.out_of_order_rejected += 1
            return OUT_OF_ORDER_REJECTED
        later = log[i + 1 :]
        del log[i + 1 :]
        del times[i + 1 :]
        self._restore(log[i].snap)
        for entry in later:
            self._count(entry.outcome, -1)
        outcome = self._apply(ev, kind)
        self._count(outcome, +1)
        self._append_raw(t, ev, outcome)
        for entry in later:
            out = self._apply(entry.event, _KIND[type(entry.event)])
            self._count(out, +1)
            self._append_raw(entry.t, entry.event, out)
        self.out_of_order_refiltered += 1
        return outcome[1]

    def _append_raw(self, t: float, ev, outcome) -> None:
        self._seq += 1
        self._log.append(_Entry(t, self._seq, ev, self._snap(), outcome))
        self._times.append(t)
