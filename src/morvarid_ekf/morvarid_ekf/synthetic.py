"""SIMULATED sensor data and survey runs for the EKF's tests and benches (pure numpy).

Design notes: ``docs/design/ekf.md``, section ``morvarid_ekf.synthetic``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_model.dynamics import f as hull_f
from morvarid_model.dynamics import tau_to_thrust
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID, HullParams
from morvarid_model.thrusters import THRUSTERS_150N, ThrusterParams

from .estimator import Estimator, GnssFix, GnssVelocity, Heading, ImuSample, ThrustCommand


@dataclass(frozen=True)
class SensorErrorModel:
    """Simulated sensor rates and errors (SI; see the module docstring)."""

    gnss_rate: float = 5.0
    gnss_white_sigma: float = 0.7
    gnss_bias_sigma: float = 0.2
    gnss_bias_tau: float = 600.0
    gnss_vel_sigma: float = 0.05
    compass_rate: float = 10.0
    compass_sigma: float = math.radians(0.5)
    imu_rate: float = 50.0
    gyro_sigma: float = 0.002
    accel_sigma: float = 0.05


class SimulatedSensors:
    """Seeded simulated GNSS, GNSS velocity, compass and IMU readings of a true state."""

    def __init__(self, model: SensorErrorModel = SensorErrorModel(), seed: int = 0):
        self.model = model
        self.rng = np.random.default_rng(seed)
        self.bias = self.rng.normal(0.0, model.gnss_bias_sigma, 2)
        self._bias_t: float | None = None

    def bias_at(self, t: float) -> np.ndarray:
        """Advance the Gauss-Markov bias to t (exact discretisation) and return it."""
        m = self.model
        if self._bias_t is not None and t > self._bias_t:
            a = math.exp(-(t - self._bias_t) / m.gnss_bias_tau)
            self.bias = a * self.bias + m.gnss_bias_sigma * math.sqrt(
                1.0 - a * a
            ) * self.rng.normal(0.0, 1.0, 2)
        self._bias_t = t
        return self.bias.copy()

    def gnss_fix(self, t: float, s) -> GnssFix:
        m = self.model
        b = self.bias_at(t)
        w = self.rng.normal(0.0, m.gnss_white_sigma, 2)
        var = m.gnss_white_sigma**2 + m.gnss_bias_sigma**2
        return GnssFix(t, s[0] + b[0] + w[0], s[1] + b[1] + w[1], np.diag([var, var]))

    def gnss_velocity(self, t: float, s) -> GnssVelocity:
        m = self.model
        c, sn = math.cos(s[2]), math.sin(s[2])
        w = self.rng.normal(0.0, m.gnss_vel_sigma, 2)
        var = m.gnss_vel_sigma**2
        return GnssVelocity(
            t, s[3] * c - s[4] * sn + w[0], s[3] * sn + s[4] * c + w[1], np.diag([var, var])
        )

    def heading(self, t: float, s) -> Heading:
        m = self.model
        yaw = float(wrap_pi(s[2] + self.rng.normal(0.0, m.compass_sigma)))
        return Heading(t, yaw, m.compass_sigma**2)

    def imu(self, t: float, s, accel) -> ImuSample:
        m = self.model
        w = self.rng.normal(0.0, 1.0, 3)
        return ImuSample(
            t,
            s[5] + m.gyro_sigma * w[0],
            accel[0] + m.accel_sigma * w[1],
            accel[1] + m.accel_sigma * w[2],
            m.gyro_sigma**2,
            m.accel_sigma**2,
        )


def survey_path(
    lines: int = 3,
    length: float = 150.0,
    spacing: float = 25.0,
    start=(0.0, 0.0),
    step: float = 1.0,
    lead_in: float = 10.0,
) -> np.ndarray:
    """A lawnmower pattern: W->E and E->W lines joined by half-circle turns (simulated).

    Points every ``step`` m; the first line starts ``lead_in`` m west of ``start`` and the
    lines are stacked northwards, like the paper's field runs (150 m lines, 25 m apart):
    the planner's ``boustrophedon`` (morvarid_guidance.planner).
    """
    from morvarid_guidance.planner import boustrophedon

    return boustrophedon(lines, length, spacing, step, lead_in, tuple(start)).points


@dataclass
class LineFollower:
    """Line-of-sight path following with heading PD and speed PI (simulated controller).

    Sees the true state; returns the thrust commands (T_port, T_stbd) in N through the
    inverse of eq 4. Only here to make survey-like ground truth for the EKF tests.
    """

    path: np.ndarray
    speed: float = 1.1
    lookahead: float = 6.0
    hull: HullParams = MORVARID
    max_thrust: float = 150.0
    kp_psi: float = 800.0
    kd_psi: float = 4000.0
    kp_u: float = 200.0
    index: int = 0
    done: bool = False
    _step: float = field(default=1.0)

    def __call__(self, t: float, s) -> tuple[float, float]:
        x, y, psi, u, _, r = (float(v) for v in s)
        p = self.path
        lo, hi = self.index, min(len(p), self.index + 40)
        d2 = (p[lo:hi, 0] - x) ** 2 + (p[lo:hi, 1] - y) ** 2
        self.index = lo + int(np.argmin(d2))
        if self.index >= len(p) - 2:
            self.done = True
            return 0.0, 0.0
        j = min(len(p) - 1, self.index + int(round(self.lookahead / self._step)))
        psi_d = math.atan2(p[j, 1] - y, p[j, 0] - x)
        err = wrap_pi(psi_d - psi)
        h = self.hull
        ud = self.speed
        ff = h.du * ud + h.du2 * ud * abs(ud) + h.du3 * ud**3
        tau_u = ff + self.kp_u * (ud - u)
        tau_r = self.kp_psi * err - self.kd_psi * r
        tp, ts = tau_to_thrust(tau_u, tau_r, h)
        lo_t, hi_t = -0.5 * self.max_thrust, self.max_thrust
        return min(max(tp, lo_t), hi_t), min(max(ts, lo_t), hi_t)


@dataclass
class SurveyRun:
    """A simulated run: truth at the IMU epochs and the time-ordered sensor events."""

    t: np.ndarray  # (N,) s, truth sample times (IMU rate)
    truth: np.ndarray  # (N, 6) [x, y, psi (continuous), u, v, r]
    current: np.ndarray  # (N, 2) true water current, ENU m/s
    events: list  # time-ordered GnssFix / GnssVelocity / Heading / ImuSample / ThrustCommand
    gnss_bias: np.ndarray  # (M, 3) [t, b_e, b_n] at each fix

    def truth_at(self, t: float) -> np.ndarray:
        k = int(round((t - self.t[0]) / (self.t[1] - self.t[0])))
        return self.truth[k]


def simulate_survey(
    duration: float = 480.0,
    env: EnvironmentParams | None = None,
    sensors: SensorErrorModel = SensorErrorModel(),
    seed: int = 0,
    hull: HullParams = MORVARID,
    thrusters: ThrusterParams = THRUSTERS_150N,
    path: np.ndarray | None = None,
    sim_dt: float = 0.01,
    control_rate: float = 10.0,
    x0=None,
) -> SurveyRun:
    """Run the simulated hull along a survey and sample the simulated sensors."""
    env = env or EnvironmentParams()
    path = survey_path() if path is None else path
    if x0 is None:
        p0, p1 = path[0], path[1]
        x0 = [p0[0], p0[1], math.atan2(p1[1] - p0[1], p1[0] - p0[0]), 1.0, 0.0, 0.0]
    sim = HullSimulator(hull, thrusters, env, dt=sim_dt, x0=x0)
    ctrl = LineFollower(path, hull=hull, max_thrust=thrusters.max_thrust)
    sens = SimulatedSensors(sensors, seed)
    nsteps = int(round(duration / sim_dt))

    def every(rate: float) -> int:
        k = int(round(1.0 / (rate * sim_dt)))
        if abs(k * rate * sim_dt - 1.0) > 1e-9:
            raise ValueError(f"rate {rate} Hz is not a multiple of the sim step")
        return k

    k_imu, k_comp, k_gnss, k_ctrl = (
        every(sensors.imu_rate),
        every(sensors.compass_rate),
        every(sensors.gnss_rate),
        every(control_rate),
    )
    ts, truth, cur, events, biases = [], [], [], [], []
    cmd = (0.0, 0.0)
    environment = sim.environment
    for k in range(nsteps + 1):
        t = k * sim_dt
        s = sim.state
        if k % k_ctrl == 0:
            cmd = ctrl(t, s)
            events.append(ThrustCommand(t, cmd[0], cmd[1]))
        if k % k_imu == 0:
            c = environment.current(t)
            tw = environment.tau_w(t)
            d = hull_f(s, sim.tau(), hull, c, tw)
            accel = (d[3] - s[5] * s[4], d[4] + s[5] * s[3])
            events.append(sens.imu(t, s, accel))
            ts.append(t)
            truth.append(s)
            cur.append(c)
        if k % k_comp == 0:
            events.append(sens.heading(t, s))
        if k % k_gnss == 0:
            fix = sens.gnss_fix(t, s)
            events.append(fix)
            biases.append((t, *sens.bias))
            events.append(sens.gnss_velocity(t, s))
        if k < nsteps:
            sim.step(*cmd)
    return SurveyRun(
        np.array(ts), np.array(truth), np.array(cur), events, np.array(biases).reshape(-1, 3)
    )


@dataclass
class FilterTrace:
    """Estimates recorded during ``run_filter`` at each evaluation epoch."""

    t: np.ndarray
    x: np.ndarray  # (K, n)
    P: np.ndarray  # (K, n, n)
    truth: np.ndarray  # (K, 6)
    current: np.ndarray  # (K, 2)
    estimator: Estimator
    outcomes: list  # the outcome code of every event fed, in feeding order


def run_filter(run: SurveyRun, est: Estimator, eval_every: float = 0.1, events=None) -> FilterTrace:
    """Feed the run's events (or ``events``) and record x, P after each ``eval_every`` s.

    The record is taken once all events stamped at an evaluation epoch are processed,
    from the first epoch after initialisation.
    """
    evs = run.events if events is None else events
    dt = run.t[1] - run.t[0]
    step = int(round(eval_every / dt))
    ts, xs, Ps, tr, cur, outcomes = [], [], [], [], [], []
    n_ev = len(evs)
    i = 0
    for k in range(0, len(run.t), step):
        t = run.t[k]
        while i < n_ev and evs[i].t <= t + 1e-9:
            outcomes.append(est.process(evs[i]))
            i += 1
        if est.initialized:
            x, P, _ = est.state_at(t)
            ts.append(t)
            xs.append(x)
            Ps.append(P)
            tr.append(run.truth[k])
            cur.append(run.current[k])
    return FilterTrace(
        np.array(ts), np.array(xs), np.array(Ps), np.array(tr), np.array(cur), est, outcomes
    )


def errors(trace: FilterTrace, current: bool = False) -> np.ndarray:
    """Estimate minus truth of [x, y, psi, u, v, r] (psi wrapped), shape (K, 6).

    With ``current`` the water-current error [c_e, c_n] is appended (K, 8); the filter
    must then carry the current states.
    """
    e = trace.x[:, :6] - trace.truth
    e[:, 2] = wrap_pi(e[:, 2])
    if current:
        c = trace.estimator.layout.c
        if c < 0:
            raise ValueError("the filter has no current states")
        e = np.hstack([e, trace.x[:, c : c + 2] - trace.current])
    return e


def nees(trace: FilterTrace, current: bool = False) -> np.ndarray:
    """Normalised estimation error squared at each epoch: e^T P^-1 e.

    Over [x, y, psi, u, v, r] (6 dof), plus the water current (8 dof) with ``current``.
    """
    e = errors(trace, current)
    idx = [0, 1, 2, 3, 4, 5]
    if current:
        c = trace.estimator.layout.c
        idx += [c, c + 1]
    Ps = trace.P[:, idx][:, :, idx]
    sol = np.linalg.solve(Ps, e[:, :, None])[:, :, 0]
    return np.einsum("ki,ki->k", e, sol)
