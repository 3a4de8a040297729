#!/usr/bin/env python3
"""Benchmark of the Morvarid EKF against filterpy's ExtendedKalmanFilter (same process).

Both filters run the *same* model and the *same* simulated data (``morvarid_ekf.synthetic``:
a survey of the simulated hull with the project's GNSS/compass/IMU error model): the
discrete hull model, its Jacobian F and Q come from ``morvarid_ekf.model.ProcessModel``
and the measurement functions and Jacobians from ``morvarid_ekf.filter.HullEkf``, the
thrust goes through the same thruster lag, and the heading residual is wrapped in both.
filterpy has no gating, so for the comparison run our gates are opened (1e12); the
timing of our filter is also printed with its default gates. Printed:

- microseconds per predict + update (one sensor message) for our ``HullEkf`` (its
  default compiled path, numba kernels, and its numpy path, ``compiled=False``), for
  the full ``Estimator`` (event handling, history snapshots for out-of-order input,
  statistics) and for filterpy;
- the largest difference of the state (heading wrapped) and of P between the two;
- the speed ratio filterpy / ours (target >= 2), and for the numpy path;
- where the time goes: the part both runs share (the event loop, the thruster lag,
  ``ProcessModel.step`` and the IMU's accelerometer model, timed alone on the same
  events by ``run_shared``) and the rest, each filter's own algebra, with its ratio.

Fairness: filterpy is driven through its own ``predict``/``update`` (Joseph form, as
ours); it gets the same model functions ours uses, in their fastest form (a constant
heading H, a cached IMU R, the thruster lag state read in place), and nothing of ours
is skipped (ours also gates, symmetrises P and Cholesky-checks it after every update).

Timing: CPU time of this process (``time.process_time``), not wall time: on this
shared 2-core box other processes' load then does not count as ours; repeats are
interleaved and the best of each is kept.

Usage: bench/bench_ekf.py [--duration 120] [--repeat 7] [--current]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from morvarid_common.angles import wrap_pi
from morvarid_ekf.estimator import (
    Estimator,
    GnssFix,
    Heading,
    ImuSample,
    ThrustCommand,
)
from morvarid_ekf.filter import HullEkf
from morvarid_ekf.synthetic import simulate_survey
from morvarid_model.environment import EnvironmentParams

from morvarid_ekf.config import EkfConfig


def _initial(ekf: HullEkf, run) -> tuple[float, np.ndarray, np.ndarray]:
    x, P = ekf.default_prior()
    x[:6] = run.truth[0]
    P[0, 0] = P[1, 1] = 1.0
    P[2, 2] = 0.01
    P[3, 3] = P[4, 4] = 0.1
    P[5, 5] = 0.01
    return float(run.t[0]), x, P


def run_ours(cfg: EkfConfig, run, record: bool):
    ekf = HullEkf(cfg)
    t0, x0, P0 = _initial(ekf, run)
    ekf.initialize(t0, x0, P0)
    xs, Ps = [], []
    n_upd = 0
    start = time.process_time()
    for ev in run.events:
        ekf.predict(ev.t)
        tp = type(ev)
        if tp is ThrustCommand:
            ekf.set_command(ev.port, ev.stbd)
            continue
        if tp is ImuSample:
            ekf.update_imu(ev.yaw_rate, ev.ax, ev.ay, ev.var_rate, ev.var_accel)
        elif tp is Heading:
            ekf.update_heading(ev.yaw, ev.var)
        elif tp is GnssFix:
            ekf.update_gnss_position(ev.e, ev.n, ev.cov)
        else:
            ekf.update_gnss_velocity(ev.ve, ev.vn, ev.cov)
        n_upd += 1
        if record:
            xs.append(ekf.x.copy())
            Ps.append(ekf.P.copy())
    elapsed = time.process_time() - start
    return elapsed, n_upd, xs, Ps, ekf


def run_estimator(cfg: EkfConfig, run):
    est = Estimator(cfg)
    n_upd = sum(1 for ev in run.events if type(ev) is not ThrustCommand)
    start = time.process_time()
    for ev in run.events:
        est.process(ev)
    return time.process_time() - start, n_upd, est


def run_shared(cfg: EkfConfig, run):
    """The work both filters share, with no filter algebra at all: the event loop, the
    thruster lag, ``ProcessModel.step`` (x+, F, Q) per sub-step and, per IMU sample, the
    accelerometer model and its H (``body_accel``). The state is only propagated (the
    model's cost does not depend on where it is evaluated)."""
    holder = HullEkf(cfg)
    t, x, _ = _initial(holder, run)
    model, th = holder.model, holder.thrusters
    cmd = (0.0, 0.0)
    max_dt = cfg.max_predict_dt
    n_upd = 0
    start = time.process_time()
    for ev in run.events:
        dt = ev.t - t
        if dt > 0.0:
            steps = max(1, math.ceil(dt / max_dt - 1e-9))
            h = dt / steps
            for _ in range(steps):
                th.step(cmd[0], cmd[1], h)
                x, F, Q = model.step(x, holder._tau(th.mean_port, th.mean_stbd), h)
            t = ev.t
        tp = type(ev)
        if tp is ThrustCommand:
            cmd = (ev.port, ev.stbd)
            continue
        if tp is ImuSample:
            model.body_accel(x, holder._tau(th.t_port, th.t_stbd))
        n_upd += 1
    return time.process_time() - start, n_upd


class _ModelEkf(ExtendedKalmanFilter):
    """filterpy's EKF with the state prediction of our discrete model (predict_x)."""

    x_next = None

    def predict_x(self, u=0):
        self.x = self.x_next


def run_filterpy(cfg: EkfConfig, run, record: bool):
    holder = HullEkf(cfg)  # measurement functions and the model, evaluated at filterpy's x
    model = holder.model
    n = holder.n
    t0, x0, P0 = _initial(holder, run)
    kf = _ModelEkf(dim_x=n, dim_z=1)
    kf.x = x0.reshape(-1, 1).copy()
    kf.P = P0.copy()
    th = holder.thrusters  # the lag state the IMU model (tau_now) reads, as in ours
    cmd = (0.0, 0.0)
    t = t0
    max_dt = cfg.max_predict_dt
    cache = {}

    def jac(x, fn):
        holder.x = x.reshape(-1)
        hx, H = fn()
        cache["hx"] = hx.reshape(-1, 1)
        return H

    def hx_of(x):
        return cache["hx"]

    def heading_residual(a, b):
        r = a - b
        r[0, 0] = wrap_pi(r[0, 0])
        return r

    def imu_h():
        return holder.h_imu(True)

    H_head = np.zeros((1, n))  # constant, like ours
    H_head[0, 2] = 1.0

    def h_head():
        return holder.x[2:3].copy(), H_head

    imu_R = {}  # R of the IMU per reported variances (ours adds them to S as floats)

    gnss_R = holder.gnss_white_cov
    xs, Ps = [], []
    n_upd = 0
    start = time.process_time()
    for ev in run.events:
        dt = ev.t - t
        if dt > 0.0:
            steps = max(1, math.ceil(dt / max_dt - 1e-9))
            h = dt / steps
            for _ in range(steps):
                th.step(cmd[0], cmd[1], h)
                tau = holder._tau(th.mean_port, th.mean_stbd)
                x_next, F, Q = model.step(kf.x.reshape(-1), tau, h)
                kf.x_next = x_next.reshape(-1, 1)
                kf.F = F
                kf.Q = Q
                kf.predict()
            t = ev.t
        tp = type(ev)
        if tp is ThrustCommand:
            cmd = (ev.port, ev.stbd)
            continue
        if tp is ImuSample:
            z = np.array([[ev.yaw_rate], [ev.ax], [ev.ay]])
            key = (ev.var_rate, ev.var_accel)
            R = imu_R.get(key)
            if R is None:
                R = imu_R[key] = np.diag([ev.var_rate, ev.var_accel, ev.var_accel])
            kf.update(z, jac, hx_of, R=R, args=(imu_h,))
        elif tp is Heading:
            z = np.array([[ev.yaw]])
            kf.update(
                z, jac, hx_of, R=np.array([[ev.var]]), args=(h_head,), residual=heading_residual
            )
        elif tp is GnssFix:
            z = np.array([[ev.e], [ev.n]])
            kf.update(z, jac, hx_of, R=gnss_R(ev.cov), args=(holder.h_gnss_position,))
        else:
            z = np.array([[ev.ve], [ev.vn]])
            kf.update(z, jac, hx_of, R=ev.cov, args=(holder.h_gnss_velocity,))
        n_upd += 1
        if record:
            xs.append(kf.x.reshape(-1).copy())
            Ps.append(kf.P.copy())
    return time.process_time() - start, n_upd, xs, Ps


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=120.0, help="simulated survey, s")
    ap.add_argument("--repeat", type=int, default=7, help="timing repeats (best is kept)")
    ap.add_argument("--current", action="store_true", help="water-current states on")
    ap.add_argument(
        "--thrust-bias",
        action="store_true",
        help="thrust-line bias states on (the default filter has both)",
    )
    args = ap.parse_args()

    env = EnvironmentParams(gust_force=10, gust_moment=5, wave_force=10, wave_moment=5, seed=0)
    run = simulate_survey(args.duration, env=env, seed=0)
    # the 11-state filter by default (the README's figures); the node's default has the
    # current and thrust-line states too (16 states): --current --thrust-bias
    base = EkfConfig(water_current=args.current, thrust_bias=args.thrust_bias)
    open_gates = replace(base, gate_gnss=1e12, gate_gnss_vel=1e12, gate_compass=1e12, gate_imu=1e12)
    n_states = HullEkf(base).n
    print(f"simulated survey: {args.duration:.0f} s, {len(run.events)} events, {n_states} states")

    numpy_open = replace(open_gates, compiled=False)  # our numpy path, for comparison
    if not HullEkf(base).compiled:
        print("numba is not installed: the compiled path cannot be measured")
        return 1

    # correctness: same model, same data, gates open in ours (filterpy has none)
    _, n2, xs_fp, Ps_fp = run_filterpy(open_gates, run, record=True)
    ekf = None
    for label, cfg in (("compiled", open_gates), ("numpy", numpy_open)):
        _, n1, xs_ours, Ps_ours, e = run_ours(cfg, run, record=True)
        ekf = ekf or e
        assert n1 == n2
        dx = np.array(xs_ours) - np.array(xs_fp)
        dx[:, 2] = [wrap_pi(v) for v in dx[:, 2]]
        dP = np.array(Ps_ours) - np.array(Ps_fp)
        max_dx = float(np.max(np.abs(dx)))
        max_dP = float(np.max(np.abs(dP)))
        print(
            f"identical estimates ({label:8s}): max |x_ours - x_filterpy| = {max_dx:.3e}, "
            f"max |P_ours - P_filterpy| = {max_dP:.3e} over {n1} updates "
            f"({'OK' if max_dx <= 1e-9 and max_dP <= 1e-9 else 'DIFFERENT'} at 1e-9)"
        )

    # interleaved repeats, best of each: a load spike on this shared box then hits one
    # sample of each filter, not a whole block of one of them
    fns = {
        "ours_open": lambda: run_ours(open_gates, run, record=False),
        "ours": lambda: run_ours(base, run, record=False),
        "numpy": lambda: run_ours(numpy_open, run, record=False),
        "est": lambda: run_estimator(base, run),
        "fp": lambda: run_filterpy(open_gates, run, record=False),
        "shared": lambda: run_shared(open_gates, run),
    }
    best = {k: math.inf for k in fns}
    for _ in range(args.repeat):
        for k, fn in fns.items():
            el, n, *_ = fn()
            best[k] = min(best[k], el / n * 1e6)
    us_ours_open, us_ours, us_np, us_est, us_fp, us_sh = (
        best[k] for k in ("ours_open", "ours", "numpy", "est", "fp", "shared")
    )
    print(
        f"ours  HullEkf  predict+update: {us_ours_open:7.1f} us  (compiled, gates open: compared)"
    )
    print(f"ours  HullEkf  predict+update: {us_ours:7.1f} us  (compiled, default gates)")
    print(f"ours  HullEkf  predict+update: {us_np:7.1f} us  (numpy path, compiled=false)")
    print(f"ours  Estimator per message  : {us_est:7.1f} us  (events, history, statistics)")
    print(f"filterpy EKF   predict+update: {us_fp:7.1f} us")
    ratio = us_fp / us_ours_open
    print(
        f"speed ratio filterpy / ours  : {ratio:7.2f}x  (target >= 2: "
        f"{'met' if ratio >= 2.0 else 'NOT met'}); numpy path {us_fp / us_np:.2f}x"
    )
    own_ours, own_np, own_fp = us_ours_open - us_sh, us_np - us_sh, us_fp - us_sh
    print(f"  shared by both: event loop, thruster lag, model.step, IMU model: {us_sh:5.1f} us")
    print(
        f"  the rest, each filter's own algebra: ours {own_ours:.1f} us compiled, "
        f"{own_np:.1f} us numpy; filterpy {own_fp:.1f} us ({own_fp / own_ours:.2f}x, "
        f"{own_fp / own_np:.2f}x)"
    )
    print(f"P repairs in our run: {ekf.pd_repairs} of {ekf.pd_checks} checks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
