"""The pure filter and its event handling, without ROS: initialisation, gating,
re-initialisation, out-of-order input, outages, time-outs, P's form and repair,
the bias and stacked-H options, reset. Data: a short simulated (``synthetic``) run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_ekf.estimator import (
    BAD_INPUT,
    INITIALIZED,
    OUT_OF_ORDER_REJECTED,
    REJECTED,
    STORED,
    Estimator,
    GnssFix,
    GnssVelocity,
    Heading,
    ImuSample,
    ThrustCommand,
)
from morvarid_ekf.filter import HullEkf
from morvarid_ekf.synthetic import errors, run_filter, simulate_survey, survey_path
from morvarid_model.environment import EnvironmentParams

from morvarid_ekf.config import EkfConfig

ENV = EnvironmentParams(gust_force=10, gust_moment=5, wave_force=10, wave_moment=5, seed=7)


@pytest.fixture(scope="module")
def run():
    """60 s of a simulated survey line with a turn (simulated ground truth and sensors)."""
    return simulate_survey(duration=60.0, env=ENV, seed=7, path=survey_path(lines=2, length=40))


def _feed(est: Estimator, events) -> list[str]:
    return [est.process(ev) for ev in events]


def _final(est: Estimator):
    return est.x.copy(), est.P.copy()


# ---------------------------------------------------------------- initialisation
def test_ekf_initialises_from_the_first_fix_and_heading(run):
    cfg = EkfConfig()
    est = Estimator(cfg)
    fix = next(ev for ev in run.events if isinstance(ev, GnssFix))
    head = next(ev for ev in run.events if isinstance(ev, Heading))
    vel = next(ev for ev in run.events if isinstance(ev, GnssVelocity))
    assert est.process(ThrustCommand(0.0, 60.0, 60.0)) == STORED
    assert est.process(fix) == STORED  # no heading yet
    assert not est.initialized
    with pytest.raises(RuntimeError):
        est.state_at(1.0)
    assert est.process(vel) == STORED
    assert est.process(head) == INITIALIZED
    assert est.initialized and est.t == fix.t
    x, P = _final(est)
    assert x[0] == pytest.approx(fix.e) and x[1] == pytest.approx(fix.n)
    assert x[2] == pytest.approx(head.yaw)
    assert math.hypot(x[3], x[4]) == pytest.approx(math.hypot(vel.ve, vel.vn))
    # position variance = white + bias part of the fix (the bias prior is a state)
    white = fix.cov[0, 0] - cfg.gnss_bias_sigma**2
    assert P[0, 0] == pytest.approx(white + cfg.gnss_bias_sigma**2, rel=1e-3)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    # heading first, then the fix: the same
    est2 = Estimator(cfg)
    assert est2.process(head) == STORED
    assert est2.process(fix) == INITIALIZED
    assert est2.x[2] == pytest.approx(head.yaw)


def test_ekf_does_not_initialise_from_a_stale_heading(run):
    est = Estimator(EkfConfig(init_sync_s=0.5))
    fix = next(ev for ev in run.events if isinstance(ev, GnssFix))
    assert est.process(Heading(fix.t - 2.0, 0.3)) == STORED
    assert est.process(fix) == STORED
    assert not est.initialized
    assert est.process(Heading(fix.t + 0.1, 0.3)) == INITIALIZED


def test_ekf_reset_waits_for_a_new_fix_and_heading(run):
    est = Estimator()
    _feed(est, run.events[:500])
    assert est.initialized
    est.reset()
    assert not est.initialized and est.resets == 1
    outcomes = _feed(est, run.events[500:1000])
    assert INITIALIZED in outcomes and est.inits == 2
    assert est.initialized


# ---------------------------------------------------------------- gating
def test_ekf_single_gnss_jump_is_rejected_and_changes_nothing(run):
    evs = list(run.events)
    i = next(k for k, ev in enumerate(evs) if isinstance(ev, GnssFix) and ev.t >= 30.0)
    jumped = evs[i]._replace(e=evs[i].e + 50.0)
    est_jump, est_drop = Estimator(), Estimator()
    _feed(est_jump, evs[:i])
    _feed(est_drop, evs[:i])
    rej_before = est_jump.stats["gnss"].rejections
    assert est_jump.process(jumped) == REJECTED
    assert est_jump.stats["gnss"].rejections == rej_before + 1
    assert est_jump.stats["gnss"].last_nis > 1000
    _feed(est_jump, evs[i + 1 :])
    _feed(est_drop, evs[i + 1 :])  # the same run without that fix at all
    np.testing.assert_array_equal(est_jump.x, est_drop.x)
    np.testing.assert_array_equal(est_jump.P, est_drop.P)


def test_ekf_gate_thresholds_are_parameters(run):
    loose, tight = Estimator(), Estimator(EkfConfig(gate_gnss=0.05, gnss_reinit_after=10**6))
    _feed(loose, run.events)
    _feed(tight, run.events)
    n = loose.stats["gnss"].received
    assert loose.stats["gnss"].rejections <= 0.01 * n
    # chi2(2) has P(d2 > 0.05) = 0.975: nearly every fix fails a 0.05 gate
    assert tight.stats["gnss"].rejections > 0.9 * n


def test_ekf_persistent_gnss_shift_reinitialises_the_position(run):
    evs = [
        ev._replace(e=ev.e + 50.0) if isinstance(ev, GnssFix) and ev.t >= 30.0 else ev
        for ev in run.events
    ]
    cfg = EkfConfig(gnss_reinit_after=10)
    est = Estimator(cfg)
    tr = run_filter(run, est, events=evs)
    st = est.stats["gnss"]
    assert st.reinits == 1
    assert st.rejections >= cfg.gnss_reinit_after
    e = errors(tr)
    k = np.searchsorted(tr.t, 40.0)
    assert np.all(np.abs(e[k:, 0] - 50.0) < 2.0)  # now following the shifted fixes
    assert np.all(np.abs(e[k:, 1]) < 2.0)


def test_ekf_non_finite_input_is_refused_and_counted(run):
    est = Estimator()
    _feed(est, run.events[:300])
    x, P = _final(est)
    t = est.t
    assert est.process(GnssFix(t + 0.01, math.nan, 1.0)) == BAD_INPUT
    assert est.process(Heading(t + 0.01, math.inf)) == BAD_INPUT
    assert est.process(ImuSample(t + 0.01, 0.0, math.nan, 0.0)) == BAD_INPUT
    assert est.stats["gnss"].bad_input == 1
    assert est.stats["compass"].bad_input == 1
    assert est.stats["imu"].bad_input == 1
    np.testing.assert_array_equal(est.x, x)
    np.testing.assert_array_equal(est.P, P)
    assert est.t == t


def test_ekf_heading_innovation_is_wrapped():
    ekf = HullEkf(EkfConfig())
    x, P = ekf.default_prior()
    x[2] = math.pi - 0.01
    P[2, 2] = 1e-4
    ekf.initialize(0.0, x, P)
    res = ekf.update_heading(-math.pi + 0.01, 1e-4)  # 0.02 rad away across the cut
    assert res.accepted
    assert res.innovation[0] == pytest.approx(0.02)
    assert abs(math.remainder(ekf.x[2] - math.pi, 2 * math.pi)) < 0.011


# ---------------------------------------------------------------- time
def test_ekf_out_of_order_input_is_folded_in_exactly(run):
    """Messages shuffled by up to 0.3 s give the in-order result (history re-filter)."""
    rng = np.random.default_rng(11)
    evs = list(run.events)
    delayed = [ev.t + (rng.uniform(0, 0.3) if rng.random() < 0.3 else 0.0) for ev in evs]
    order = np.argsort(delayed, kind="stable")
    shuffled = [evs[k] for k in order]
    first_fix = next(k for k, ev in enumerate(evs) if isinstance(ev, GnssFix))
    # keep the first fix and heading in place so both filters start alike
    head = evs[: first_fix + 1]
    rest_sh = [ev for ev in shuffled if not any(ev is h for h in head)]
    # the reference: the same messages in stamp order (messages with equal stamps keep
    # their arrival order, which is what the history re-filter does too)
    rest_in = sorted(rest_sh, key=lambda ev: ev.t)
    a, b = Estimator(), Estimator()
    _feed(a, head + rest_in)
    _feed(b, head + rest_sh)
    assert b.out_of_order_refiltered > 100 and b.out_of_order_rejected == 0
    assert a.out_of_order_refiltered == 0
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.P, a.P, rtol=0, atol=1e-12)
    for name in ("gnss", "gnss_vel", "compass", "imu"):
        assert b.stats[name].updates == a.stats[name].updates, name
        assert b.stats[name].rejections == a.stats[name].rejections, name


def test_ekf_messages_older_than_the_history_are_rejected_and_counted(run):
    est = Estimator(EkfConfig(history_s=1.0))
    _feed(est, run.events[:2000])
    x, P, t = est.x.copy(), est.P.copy(), est.t
    old = GnssFix(t - 1.5, 0.0, 0.0)
    assert est.process(old) == OUT_OF_ORDER_REJECTED
    assert est.out_of_order_rejected == 1
    np.testing.assert_array_equal(est.x, x)
    np.testing.assert_array_equal(est.P, P)


def test_ekf_dead_reckons_through_a_gnss_outage_with_growing_covariance(run):
    a, b = 30.0, 50.0
    evs = [
        ev for ev in run.events if not (isinstance(ev, (GnssFix, GnssVelocity)) and a <= ev.t < b)
    ]
    est = Estimator()
    tr = run_filter(run, est, events=evs)
    inside = (tr.t >= a) & (tr.t < b)
    var = tr.P[inside, 0, 0] + tr.P[inside, 1, 1]
    assert np.all(np.diff(var) >= -1e-12)  # only prediction: P can only grow
    assert var[-1] > var[0] * 1.05
    e = errors(tr)
    k_end = np.flatnonzero(inside)[-1]
    d2 = e[k_end, :2] @ np.linalg.solve(tr.P[k_end, :2, :2], e[k_end, :2])
    assert d2 < 13.82  # within the filter's own 99.9 % ellipse: honest, not overconfident
    after = tr.t >= b + 5.0
    assert np.all(tr.P[after, 0, 0] < tr.P[k_end, 0, 0])


def test_ekf_reports_sensors_past_their_time_out(run):
    est = Estimator()
    _feed(est, [ev for ev in run.events if ev.t < 30.0])
    assert est.stale_sensors(30.0) == []
    _feed(est, [ev for ev in run.events if 30.0 <= ev.t < 32.0 and not isinstance(ev, GnssFix)])
    assert est.stale_sensors(32.0) == ["gnss"]
    ages = est.sensor_ages(32.0)
    assert ages["gnss"] == pytest.approx(32.0 - 29.8) and ages["imu"] < 0.05


def test_ekf_thrust_command_times_out_to_zero():
    cfg = EkfConfig(thrust_timeout=1.0)
    est = Estimator(cfg)
    est.process(ThrustCommand(0.0, 60.0, 60.0))
    est.process(GnssFix(0.0, 0.0, 0.0))
    est.process(Heading(0.0, 0.0))
    est.process(GnssVelocity(0.0, 1.1, 0.0))
    assert est.initialized
    x5, _, _ = est.state_at(5.0)
    x30, _, _ = est.state_at(30.0)
    assert x30[3] < 0.5 * x5[3]  # coasting after the time-out
    assert est.thrust_stale(5.0) and not est.thrust_stale(0.5)
    est.process(ThrustCommand(0.5, 60.0, 60.0))
    assert est.ekf.cmd == (60.0, 60.0)
    est.process(ImuSample(3.0, 0.0))
    assert est.ekf.cmd == (0.0, 0.0)


# ---------------------------------------------------------------- covariance
def test_ekf_update_is_the_joseph_form_and_exactly_symmetric(run):
    est = Estimator()
    _feed(est, run.events[:1500])
    ekf = est.ekf
    P0, x0 = ekf.P.copy(), ekf.x.copy()
    fix = GnssFix(ekf.t, ekf.x[0] + 0.5, ekf.x[1] - 0.3, None)
    hx, H = ekf.h_gnss_position()
    R = ekf.gnss_white_cov(None)
    res = ekf.update_gnss_position(fix.e, fix.n, None)
    assert res.accepted
    S = H @ P0 @ H.T + R
    K = P0 @ H.T @ np.linalg.inv(S)
    A = np.eye(ekf.n) - K @ H
    joseph = A @ P0 @ A.T + K @ R @ K.T
    np.testing.assert_allclose(ekf.P, joseph, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ekf.x, x0 + K @ (np.array([fix.e, fix.n]) - hx), atol=1e-12)
    assert np.array_equal(ekf.P, ekf.P.T)
    assert res.nis == pytest.approx(float(res.innovation @ np.linalg.solve(S, res.innovation)))


def test_ekf_broken_covariance_is_repaired_and_counted(run):
    est = Estimator()
    _feed(est, run.events[:500])
    ekf = est.ekf
    assert ekf.pd_repairs == 0
    w, Q = np.linalg.eigh(ekf.P)
    w[0] = -1e-3  # corrupt P
    ekf.P = (Q * w) @ Q.T
    assert not ekf.check_pd()
    assert ekf.pd_repairs == 1
    assert np.all(np.linalg.eigvalsh(ekf.P) > 0)
    _feed(est, run.events[500:1000])
    assert ekf.pd_repairs == 1  # and no more afterwards


def test_ekf_consider_bias_keeps_its_prior(run):
    cfg = EkfConfig(gnss_bias_mode="consider")
    est = Estimator(cfg)
    tr = run_filter(run, est)
    b = est.layout.b
    assert np.all(tr.x[:, b : b + 2] == 0.0)
    np.testing.assert_allclose(tr.P[:, b, b], cfg.gnss_bias_sigma**2, rtol=1e-9)
    # the position still carries the bias's uncertainty
    assert np.all(tr.P[10:, 0, 0] > cfg.gnss_bias_sigma**2)


def test_ekf_white_bias_mode_has_no_bias_states_and_inflates_r():
    cfg = EkfConfig(gnss_bias_mode="white")
    ekf = HullEkf(cfg)
    assert ekf.layout.b < 0
    R = ekf.gnss_white_cov(None)
    assert R[0, 0] == pytest.approx(cfg.gnss_white_sigma**2 + cfg.gnss_bias_sigma**2)
    est = HullEkf(EkfConfig())
    reported = np.diag([0.53, 0.53])
    assert est.gnss_white_cov(reported)[0, 0] == pytest.approx(0.53 - 0.04)


def test_ekf_paper_stacked_update_does_not_depend_on_t(run):
    """eq 9's H = diag(1,1,1,1/T,1/T,1): with R scaled alike, T is only a unit."""
    a = Estimator(EkfConfig(stacked_h_paper=True, stacked_t=0.2))
    b = Estimator(EkfConfig(stacked_h_paper=True, stacked_t=1.0))
    _feed(a, run.events)
    _feed(b, run.events)
    assert a.stats["gnss"].updates > 250
    assert a.stats["compass"].updates == 0  # folded into the stacked update
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.P, b.P, atol=1e-9)
    e = a.x[:6] - run.truth[-1]
    assert math.hypot(e[0], e[1]) < 1.5 and abs(e[3]) < 0.1


# ---------------------------------------------------------------- sparse update paths
def _random_filter(cfg: EkfConfig, seed: int, scale: float = 1.0) -> HullEkf:
    """A filter at a random (but plausible) state with a random, well-conditioned P."""
    rng = np.random.default_rng(seed)
    ekf = HullEkf(cfg)
    n = ekf.n
    x = np.zeros(n)
    x[:6] = [
        rng.uniform(-50, 50),
        rng.uniform(-50, 50),
        rng.uniform(-math.pi, math.pi),
        rng.uniform(0.3, 2.0),
        rng.uniform(-0.2, 0.2),
        rng.uniform(-0.1, 0.1),
    ]
    x[6:] = rng.normal(0, 0.05, n - 6)
    A = rng.normal(0, 0.1, (n, n))
    P = A @ A.T + np.diag(rng.uniform(0.01, 0.5, n))
    ekf.initialize(0.0, x, scale * P)
    ekf.thrusters.reset(60.0, 80.0)
    return ekf


def _textbook(ekf: HullEkf, z, hx, H, R, angle: bool = False):
    """The textbook Joseph-form EKF update with the dense H of the public h_* models."""
    P, x = ekf.P, ekf.x
    nu = np.asarray(z, dtype=float) - hx
    if angle:
        nu[0] = math.remainder(nu[0], 2 * math.pi)
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    if ekf.cfg.gnss_bias_mode == "consider":
        b = ekf.layout.b
        K[b : b + 2] = 0.0
    A = np.eye(ekf.n) - K @ H
    return x + K @ nu, A @ P @ A.T + K @ R @ K.T, float(nu @ np.linalg.solve(S, nu))


_OPEN = {"gate_gnss": 1e12, "gate_gnss_vel": 1e12, "gate_compass": 1e12, "gate_imu": 1e12}
SPARSE_CONFIGS = {
    "default": EkfConfig(**_OPEN),
    "white": EkfConfig(gnss_bias_mode="white", **_OPEN),
    "consider": EkfConfig(gnss_bias_mode="consider", **_OPEN),
    "current": EkfConfig(water_current=True, **_OPEN),
    "no_accel": EkfConfig(use_accelerometer=False, disturbance_states=False, **_OPEN),
}


def _sensor_cases(ekf: HullEkf):
    """(textbook arguments z, hx, H, R, angle; update method name; its arguments)."""
    cov = np.array([[0.6, 0.05], [0.05, 0.5]])
    hx, H = ekf.h_gnss_position()
    z = hx + [0.4, -0.3]
    yield (z, hx, H, ekf.gnss_white_cov(cov), False), "update_gnss_position", (*z, cov)
    hx, H = ekf.h_gnss_velocity()
    z = hx + [0.05, 0.02]
    vcov = np.array([[0.01, 0.001], [0.001, 0.012]])
    yield (z, hx, H, vcov, False), "update_gnss_velocity", (*z, vcov)
    H = np.zeros((1, ekf.n))
    H[0, 2] = 1.0
    yaw = math.remainder(ekf.x[2] + 3.0, 2 * math.pi)  # across the +-pi cut for most draws
    yield ([yaw], ekf.x[2:3], H, np.array([[1e-3]]), True), "update_heading", (yaw, 1e-3)
    if ekf.cfg.use_accelerometer:
        hx, H = ekf.h_imu(True)
        z = hx + [0.003, 0.05, -0.04]
        R = np.diag([4e-6, 1e-3, 1e-3])
        yield (z, hx, H, R, False), "update_imu", (*z, 4e-6, 1e-3)
    else:
        hx, H = ekf.h_imu(False)
        z = hx + [0.003]
        yield (z, hx, H, np.array([[4e-6]]), False), "update_imu", (z[0], 0.1, 0.1, 4e-6)


@pytest.mark.parametrize("name", list(SPARSE_CONFIGS))
def test_ekf_sparse_updates_equal_the_textbook_dense_update(name):
    """Each sensor's sparse update (rows of P, floats for S) is the dense Joseph update."""
    cfg = SPARSE_CONFIGS[name]
    for seed in range(5):
        for (z, hx, H, R, angle), method, args in _sensor_cases(_random_filter(cfg, seed)):
            f = _random_filter(cfg, seed)
            x0 = f.x.copy()
            x_ref, P_ref, nis_ref = _textbook(f, z, hx, H, R, angle)
            res = getattr(f, method)(*args)
            assert res.accepted, method
            assert res.nis == pytest.approx(nis_ref, rel=1e-9), method
            x_ref[2] = math.remainder(x_ref[2], 2 * math.pi)
            np.testing.assert_allclose(f.x, x_ref, rtol=0, atol=1e-11, err_msg=method)
            np.testing.assert_allclose(f.P, P_ref, rtol=0, atol=1e-12, err_msg=method)
            assert np.array_equal(f.P, f.P.T), method
            if cfg.gnss_bias_mode == "consider":
                b = f.layout.b
                np.testing.assert_array_equal(f.x[b : b + 2], x0[b : b + 2])


def test_ekf_rejected_sparse_update_leaves_the_filter_untouched():
    for cfg in (EkfConfig(), EkfConfig(gnss_bias_mode="white")):
        ekf = _random_filter(cfg, 3, scale=1e-4)  # confident: 1 m, 1 rad are outliers
        x, P = ekf.x.copy(), ekf.P.copy()
        assert not ekf.update_gnss_position(ekf.x[0] + 100.0, ekf.x[1]).accepted
        assert not ekf.update_gnss_velocity(50.0, 0.0).accepted
        assert not ekf.update_heading(ekf.x[2] + 1.0, 1e-4).accepted
        assert not ekf.update_imu(5.0, 0.0, 0.0).accepted
        assert not ekf.update_imu(5.0).accepted
        np.testing.assert_array_equal(ekf.x, x)
        np.testing.assert_array_equal(ekf.P, P)
        assert ekf.pd_checks == 0


def test_ekf_still_water_rates_are_rates_without_current():
    """The current-free fast path of the model is ``rates`` at c = 0, bit for bit."""
    from morvarid_model.params import MORVARID
    from morvarid_model.rates import hull_coeffs, rates, still_water_rates

    rng = np.random.default_rng(8)
    k = hull_coeffs(MORVARID)
    for _ in range(200):
        psi, u, v, r = (
            rng.uniform(-3, 3),
            rng.uniform(-1, 2),
            rng.normal(0, 0.3),
            rng.normal(0, 0.2),
        )
        tau = rng.uniform(-150, 150, 3).tolist()
        xd, yd, ud, vd, rd, Ju, Jv, Jr = rates(psi, u, v, r, *tau, 0.0, 0.0, k)
        c, s, *fast = still_water_rates(psi, u, v, r, *tau, k)
        assert (c, s) == (math.cos(psi), math.sin(psi))
        assert fast == [xd, yd, ud, vd, rd, *Ju[1:4], *Jv[1:4], *Jr[1:4]]
        assert Ju[0] == Jv[0] == Jr[0] == 0.0  # no heading dependence in still water


def _twin(ekf: HullEkf) -> HullEkf:
    """A filter in the same state as ``ekf`` but without its Cholesky factor."""
    twin = HullEkf(ekf.cfg)
    twin.restore(ekf.snapshot())
    return twin


def test_ekf_predict_from_the_cholesky_factor_is_exact_and_symmetric():
    """After an update the prediction propagates the check's factor, (F C)(F C)^T + Q:
    the same P- as F P F^T + Q to rounding, exactly symmetric; a P set from outside or
    changed by a re-initialisation is never propagated through a stale factor."""
    ekf = _random_filter(EkfConfig(), 2, scale=0.1)
    ekf.set_command(60.0, 90.0)
    assert ekf.update_gnss_position(ekf.x[0] + 0.2, ekf.x[1] - 0.1).accepted
    assert ekf._chol is not None and ekf._chol_of is ekf.P
    twin = _twin(ekf)  # no factor: the plain F P F^T + Q, symmetrised
    assert twin._chol_of is not twin.P
    for f in (ekf, twin):
        f.predict(0.02)
        assert np.array_equal(f.P, f.P.T)
    np.testing.assert_allclose(ekf.P, twin.P, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(ekf.x, twin.x, rtol=0, atol=0)
    # a multi-step prediction after an update: first step from the factor, then plain
    assert ekf.update_heading(ekf.x[2] + 0.01).accepted
    twin = _twin(ekf)
    ekf.predict(0.2)
    twin.predict(0.2)
    assert np.array_equal(ekf.P, ekf.P.T)
    np.testing.assert_allclose(ekf.P, twin.P, rtol=1e-12, atol=1e-16)
    # P changed behind the factor's back: the factor must not be used
    for change in ("assign", "reset"):
        assert ekf.update_heading(ekf.x[2] + 0.01).accepted
        if change == "assign":
            ekf.P = ekf.P * 2.0
        else:
            ekf.reset_position(ekf.x[0], ekf.x[1])
        twin = _twin(ekf)
        t = ekf.t + 0.02
        ekf.predict(t)
        twin.predict(t)
        np.testing.assert_array_equal(ekf.P, twin.P)
