"""The compiled covariance algebra (morvarid_ekf.kernels) against the numpy path.

The filter has two implementations of the same algebra: the numba kernels (default)
and the numpy path (``compiled: false``, and the fallback without numba). A whole
simulated survey through both must give the same estimates to rounding (x to 1e-9,
P to 1e-9 relative), in every state layout and bias mode, with every update kind
(gated ones included).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_ekf.estimator import Estimator, GnssFix
from morvarid_ekf.filter import HullEkf
from morvarid_ekf.synthetic import run_filter, simulate_survey, survey_path
from morvarid_model.environment import EnvironmentParams

from morvarid_ekf import kernels
from morvarid_ekf.config import EkfConfig

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")

ENV = EnvironmentParams(gust_force=10, gust_moment=5, wave_force=10, wave_moment=5, seed=3)


@pytest.fixture(scope="module")
def run():
    return simulate_survey(duration=60.0, env=ENV, seed=5, path=survey_path(lines=2, length=40))


def _filter_run(cfg: EkfConfig, run, outage=(20.0, 35.0)):
    """The run through the Estimator (initialisation, gating, statistics) with the GNSS
    fixes of ``outage`` left out; x and P every 0.1 s and every event's outcome."""
    events = [
        ev for ev in run.events if not (type(ev) is GnssFix and outage[0] <= ev.t < outage[1])
    ]
    est = Estimator(cfg)
    trace = run_filter(run, est, events=events)
    return est.ekf, trace.x, trace.P, trace.outcomes


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"water_current": True},
        {"gnss_bias_mode": "consider"},
        {"gnss_bias_mode": "white", "disturbance_states": False},
        {"use_accelerometer": False},
        {"gate_gnss": 2.0, "gate_imu": 3.0},  # tight gates: some updates are rejected
    ],
    ids=["default", "current", "consider", "white", "gyro_only", "tight_gates"],
)
def test_compiled_and_numpy_paths_agree_over_a_survey(run, changes):
    cfg = replace(EkfConfig(), **changes)
    fast, xs_f, Ps_f, out_f = _filter_run(cfg, run)
    slow, xs_s, Ps_s, out_s = _filter_run(replace(cfg, compiled=False), run)
    assert fast.compiled and not slow.compiled
    assert out_f == out_s  # the same outcome of every event (gate decisions included)
    assert out_f.count("accepted") > 3000
    if "gate_gnss" in changes:
        assert out_f.count("rejected") > 0
    dx = xs_f - xs_s
    dx[:, 2] = (dx[:, 2] + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(dx)) < 1e-9
    np.testing.assert_allclose(Ps_f, Ps_s, rtol=1e-9, atol=1e-12)
    # every P of the compiled path exactly symmetric, every check passed
    assert all((P == P.T).all() for P in Ps_f[::50])
    assert fast.pd_repairs == 0 and fast.pd_checks == slow.pd_checks


def test_generic_update_and_the_paper_stacked_option_agree(run):
    for compiled in (True, False):
        ekf = HullEkf(replace(EkfConfig(), compiled=compiled))
        x, P = ekf.default_prior()
        x[:6] = [1.0, 2.0, 0.3, 1.0, 0.05, 0.01]
        ekf.initialize(0.0, x, P)
        ekf.predict(0.5)
        R = np.diag([0.5, 0.5, 1e-4, 0.01, 0.01, 1e-4])
        res = ekf.update_stacked(1.3, 2.2, 0.31, 1.05, 0.0, 0.012, R)
        assert res.accepted
        if compiled:
            xc, Pc = ekf.x.copy(), ekf.P.copy()
    # a 6x6 S with 1/T rows: inverted by Gauss-Jordan here, by LAPACK there
    np.testing.assert_allclose(xc, ekf.x, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Pc, ekf.P, rtol=1e-10, atol=1e-12)


def test_kernel_update_gate_consider_and_cholesky():
    n = 8
    rng = np.random.default_rng(1)
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    P = 0.5 * (P + P.T)
    x = rng.normal(size=n)
    H = np.zeros((2, n))
    H[0, 0] = H[1, 1] = 1.0
    H[0, 6] = H[1, 7] = 1.0  # position + bias columns, as the GNSS fix
    R = np.diag([0.5, 0.5])
    nu = np.array([0.3, -0.2])
    ok, nis, x1, P1, C, pd = kernels.update(P, x, H, R, nu, 1e12, -1, 2)
    S = H @ P @ H.T + R
    assert ok and pd and nis == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-12)
    K = P @ H.T @ np.linalg.inv(S)
    ImKH = np.eye(n) - K @ H
    joseph = ImKH @ P @ ImKH.T + K @ R @ K.T
    np.testing.assert_allclose(P1, joseph, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x1, x + K @ nu, rtol=0, atol=1e-12)
    assert (P1 == P1.T).all()
    np.testing.assert_allclose(C @ C.T, P1, rtol=0, atol=1e-12)
    assert (np.triu(C, 1) == 0).all()
    # the gate: rejected, nothing changed
    ok, nis2, x2, P2, _, _ = kernels.update(P, x, H, R, nu, 0.5 * nis, -1, 2)
    assert not ok and nis2 == nis and x2 is x and P2 is P
    # consider: the bias states (6, 7) keep their value and their covariance block
    ok, _, x3, P3, _, _ = kernels.update(P, x, H, R, nu, 1e12, 6, 2)
    assert ok and (x3[6:] == x[6:]).all()
    np.testing.assert_allclose(P3[6:, 6:], P[6:, 6:], rtol=0, atol=1e-12)
    # a covariance that is not positive definite is reported, not factored
    bad = P1.copy()
    bad[0, 0] = -1.0
    assert not kernels._cholesky_lower(bad, np.zeros((n, n)))


def test_kernel_predictions_are_f_p_ft_plus_q():
    n = 11
    rng = np.random.default_rng(2)
    A = rng.normal(size=(n, n))
    P = A @ A.T + np.eye(n)
    F = np.eye(n) + 0.02 * rng.normal(size=(n, n))
    q = rng.uniform(1e-6, 1e-4, size=n)
    want = F @ P @ F.T + np.diag(q)
    C = np.linalg.cholesky(P)
    got_f = kernels.predict_factor(F, C, q)
    got_p = kernels.predict_plain(F, P, q)
    for got in (got_f, got_p):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
        assert (got == got.T).all()
