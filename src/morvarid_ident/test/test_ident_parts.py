"""morvarid_ident's parts on short simulated runs: manoeuvres, bags, simulate, first guess."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_ident.data import actual_thrust, read_bag, smoothed
from morvarid_ident.fit import Spec, equation_error, simulate
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID, MORVARID_COUPLED

from morvarid_ident import manoeuvres as mn
from morvarid_ident import scenarios as sc
from morvarid_ident import simbag


def test_zigzag_switches_at_the_angle_and_circles_turn_both_ways():
    t, s, c = simbag.record_manoeuvre(mn.zigzag(cycles=2), MORVARID_COUPLED)
    dev = np.degrees(s[:, 2] - s[0, 2])
    diff = c[:, 1] - c[:, 0]
    flips = np.flatnonzero(np.diff(np.sign(diff)) != 0)
    assert len(flips) >= 3  # port, starboard, port...
    for k in flips:  # each switch happens when the deviation reaches +-20 deg
        assert abs(abs(dev[k + 1]) - 20.0) < 3.0
    assert dev.max() > 20.0 and dev.min() < -20.0  # the overshoot
    t, s, c = simbag.record_manoeuvre(mn.turning_circles(), sc.TRUE_DIAGONAL)
    turn = s[:, 2] - s[0, 2]
    assert turn.max() >= 2 * math.pi  # a full circle to port first
    assert turn[-1] < turn.max() - math.pi  # then back to starboard


def test_speed_steps_hold_the_heading_and_step_the_thrust():
    m = mn.speed_steps(levels=(40.0, 100.0), step=30.0)
    t, s, c = simbag.record_manoeuvre(m, MORVARID_COUPLED)
    assert np.degrees(np.abs(s[:, 2])).max() < 5.0
    assert c[t < 30].mean() == pytest.approx(40.0, abs=1.0)
    assert c[t >= 30].mean() == pytest.approx(100.0, abs=1.0)
    assert s[t > 55, 3].mean() > s[(t > 20) & (t < 30), 3].mean() + 0.3


def test_bag_round_trip_aligns_states_and_held_commands(tmp_path):
    m = mn.sequence(mn.speed_steps(levels=(50.0, 90.0), step=10.0), mn.zigzag(cycles=1))
    t, s, c = simbag.record_manoeuvre(m, MORVARID)
    simbag.write_bag(tmp_path / "b", t, s, c, meta={"note": "test"})
    got = read_bag(tmp_path / "b")
    assert got.simulated and got.source.endswith("ground_truth")
    n = len(got.t)
    np.testing.assert_allclose(got.t - got.t[0], t[:n] - t[0], atol=1e-6)
    np.testing.assert_allclose(got.states[:, [0, 1, 3, 4, 5]], s[:n][:, [0, 1, 3, 4, 5]],
                               atol=1e-6)  # fmt: skip
    np.testing.assert_allclose(got.cmd, c[:n])  # command k is the one held from t_k
    odo = read_bag(tmp_path / "b", source="odometry")
    assert odo.source.endswith("odometry/filtered")
    assert 0.01 < np.std(odo.states[:, 0] - got.states[:, 0]) < 0.1  # truth + 5 cm noise
    sm = smoothed(odo, 2.0)
    for j in (0, 4):  # x and v: the filter takes most of the white noise out
        assert np.std(sm.states[:, j] - got.states[:, j]) < 0.6 * np.std(
            odo.states[:, j] - got.states[:, j]
        )
    assert smoothed(odo, 0.0) is odo


def test_read_bag_without_thrust_is_a_clear_error(tmp_path):
    from morvarid_bag.synthetic import write_survey_bag

    write_survey_bag(tmp_path / "s", n_lines=1, length=30.0)
    got = read_bag(tmp_path / "s")  # the synthetic survey bag has thrust topics
    assert got.states.shape[1] == 6
    with pytest.raises(ValueError, match="source"):
        read_bag(tmp_path / "s", source="bogus")
    with pytest.raises(Exception, match="cannot open|not"):
        read_bag(tmp_path / "nothing")


@pytest.mark.parametrize("hull", [MORVARID, MORVARID_COUPLED])
def test_simulate_is_the_hull_simulator_at_the_same_step(hull):
    """Many lanes at once reproduce HullSimulator (same RK4, same thruster lag means)."""
    m = sc.excitation()
    t, s, c = simbag.record_manoeuvre(m, hull, dt=0.1, control_dt=0.1)
    n = 600
    spec = Spec(model=hull.model, current=True, base=hull)
    theta = np.tile(spec.start(), (3, 1))
    thrust = actual_thrust(c[:n], 0.1)
    out = simulate(spec, theta, s[:1], thrust[None], 0.1)
    for lane in range(3):
        np.testing.assert_allclose(out[lane, 0], s[: n + 1], rtol=1e-9, atol=1e-9)
    sim = HullSimulator(hull, dt=0.1, x0=s[0])
    for k in range(n):
        sim.step(*c[k])
    np.testing.assert_allclose(out[0, 0, -1], sim.state, atol=1e-9)


def test_equation_error_first_guess_on_calm_noise_free_data(tmp_path):
    true = sc.TRUE_DIAGONAL
    m = mn.sequence(mn.speed_steps(), mn.zigzag(diff=80.0))
    t, s, c = simbag.record_manoeuvre(m, true)
    simbag.write_bag(tmp_path / "b", t, s, c)
    theta = equation_error(Spec(), [read_bag(tmp_path / "b")], sc.THRUSTERS_150N)
    got = dict(zip(Spec().names, theta, strict=True))
    for n in ("m11", "m22", "m33", "du", "dv", "dr"):
        assert got[n] == pytest.approx(getattr(true, n), rel=0.05), n
    assert abs(got["misalignment"]) < math.radians(0.2)


def test_free_start_takes_the_ekf_like_start_errors_out(tmp_path):
    """States whose v carries an error (as an EKF's with the wrong hull): started from
    them, the fit's masses go wrong; with each segment's start estimated they do not."""
    from dataclasses import replace

    from morvarid_ident.fit import SIGMA_ODOMETRY, output_error

    m = mn.sequence(mn.speed_steps(levels=(40.0, 100.0), step=25.0), mn.zigzag(cycles=2))
    t, s, c = simbag.record_manoeuvre(m, sc.TRUE_DIAGONAL)
    simbag.write_bag(tmp_path / "b", t, s, c)
    series = read_bag(tmp_path / "b")
    rng = np.random.default_rng(4)
    wander = np.cumsum(rng.normal(0.0, 0.004, len(series.t)))  # a slow 0.02-0.05 m/s error
    bad = replace(series, states=series.states + np.outer(wander, [0, 0, 0, 0, 1, 0]))

    def worst(res):
        return max(abs(res.value(n) / getattr(sc.TRUE_DIAGONAL, n) - 1)
                   for n in ("m11", "m22", "m33"))  # fmt: skip

    plain = output_error(Spec(), [bad], max_nfev=20)
    free = output_error(Spec(), [bad], max_nfev=20, free_start=True, sigma=SIGMA_ODOMETRY)
    assert worst(free) < 0.5 * worst(plain)
    assert worst(free) < 0.03
