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
