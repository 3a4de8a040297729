"""Thrusters, environment, seabed and battery models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_model.battery import Battery, BatteryParams, thruster_power
from morvarid_model.environment import Environment, EnvironmentParams
from morvarid_model.seabed import GridSeabed, ShelfParams, ShelfSeabed, make_seabed
from morvarid_model.thrusters import THRUSTERS_400N, ThrusterParams, Thrusters


def test_thruster_saturation_reverse_deadband_gain():
    th = Thrusters(ThrusterParams(deadband=5.0, gain_port=0.9, gain_stbd=1.1))
    assert th.target(300.0, -300.0) == (150.0, -75.0)
    assert th.target(4.9, -4.9) == (0.0, 0.0)
    assert th.target(100.0, 100.0) == pytest.approx((90.0, 110.0))
    assert th.target(float("nan"), 10.0) == (0.0, 11.0)
    assert th.bad_commands == 1
    assert Thrusters(THRUSTERS_400N).target(500.0, 300.0) == (400.0, 300.0)
    with pytest.raises(ValueError):
        Thrusters(ThrusterParams(max_thrust=-1.0))


def test_thruster_first_order_lag():
    th = Thrusters(ThrusterParams(time_constant=0.3))
    for _ in range(30):  # 0.3 s = one time constant
        th.step(100.0, 50.0, 0.01)
    assert th.t_port == pytest.approx(100.0 * (1 - math.exp(-1)), rel=1e-9)
    assert th.t_stbd == pytest.approx(50.0 * (1 - math.exp(-1)), rel=1e-9)
    # the step's mean lies between the start and end values
    before = th.t_port
    th.step(100.0, 50.0, 0.01)
    assert before < th.mean_port < th.t_port
    inst = Thrusters(ThrusterParams(time_constant=0.0))
    assert inst.step(80.0, -10.0, 0.01) == (80.0, -10.0)


def test_environment_default_is_calm():
    env = Environment()
    for t in (0.0, 12.3, 1e4):
        assert np.all(env.tau_w(t) == 0)
        assert np.all(env.current(t) == 0)
    assert env.water_temperature(5.0) == 20.0


def test_environment_bounded_seeded_reproducible():
    p = EnvironmentParams(
        current_east=0.1,
        current_north=-0.05,
        current_var_amplitude=0.04,
        current_var_period=600.0,
        gust_force=20.0,
        gust_moment=8.0,
        wave_force=12.0,
        wave_moment=4.0,
        seed=42,
    )
    a, b = Environment(p), Environment(p)
    ts = np.linspace(0, 3600, 5001)
    wa = np.array([a.tau_w(t) for t in ts])
    wb = np.array([b.tau_w(t) for t in ts[::-1]])[::-1]  # order of calls does not matter
    assert np.array_equal(wa, wb)
    bound = a.tau_w_bound()
    assert np.all(np.abs(wa) <= bound + 1e-9)
    assert np.all(wa.std(axis=0) > 0.1 * bound)  # it does disturb
    cur = np.array([a.current(t) for t in ts])
    assert np.all(np.abs(cur - [0.1, -0.05]) <= 0.04 + 1e-12)
    assert cur[:, 0].max() - cur[:, 0].min() > 0.04  # it varies
    other = Environment(EnvironmentParams(**{**p.__dict__, "seed": 43}))
    assert not np.array_equal(wa, np.array([other.tau_w(t) for t in ts]))


def test_water_temperature_varies_within_amplitude():
    env = Environment(EnvironmentParams(water_temp=18.0, water_temp_amplitude=1.5))
    vals = [env.water_temperature(t) for t in np.linspace(0, 86400, 200)]
    assert 16.5 - 1e-9 <= min(vals) < 17.0 and 19.0 < max(vals) <= 19.5 + 1e-9


def test_shelf_seabed_slopes_north_smooth_bounded():
    sb = ShelfSeabed()
    p = sb.params
    e, n = np.meshgrid(np.linspace(-100, 300, 81), np.linspace(-50, 200, 51))
    d = sb.depth(e, n)
    plane = p.depth0 + p.slope_north * n
    assert np.all(np.abs(d - plane) <= p.relief_amplitude + 1e-9)
    assert d[-1].mean() > d[0].mean()  # deeper to the North
    # smooth: neighbouring soundings 5 m apart differ by little
    assert np.max(np.abs(np.diff(d, axis=1))) < 0.3
    assert sb.depth(10.0, 20.0) == pytest.approx(float(sb.depth(np.array(10.0), 20.0)))
    shallow = ShelfSeabed(ShelfParams(depth0=0.0, slope_north=0.0, min_depth=0.5))
    assert np.all(shallow.depth(e, n) >= 0.5)


def test_grid_seabed_bilinear_and_files(tmp_path):
    ii, jj = np.mgrid[0:5, 0:7]
    east0, north0, sp = -10.0, 20.0, 2.0
    grid = 3.0 + 0.5 * (east0 + jj * sp) + 0.25 * (north0 + ii * sp)  # a plane
    g = GridSeabed(grid, east0, north0, sp)
    for e, n in ((-9.3, 21.1), (0.0, 25.0), (1.9, 27.9)):
        assert g.depth(e, n) == pytest.approx(3.0 + 0.5 * e + 0.25 * n)
    assert g.depth(-100.0, 21.0) == pytest.approx(g.depth(east0, 21.0))  # clamped edge
    np.save(tmp_path / "g.npy", grid)
    np.savetxt(tmp_path / "g.csv", grid, delimiter=",", header="depth grid")
    for name in ("g.npy", "g.csv"):
        gf = make_seabed(str(tmp_path / name), east0, north0, sp)
        np.testing.assert_allclose(gf.depth(np.array([0.5, 1.5]), 24.0), g.depth([0.5, 1.5], 24))
    with pytest.raises(ValueError):
        GridSeabed(np.ones(4))
    assert isinstance(make_seabed(""), ShelfSeabed)


def test_battery_voltage_and_drain():
    b = Battery()
    assert b.voltage == pytest.approx(14 * 4.2)
    assert b.params.capacity_ah == pytest.approx(8000 / 50.4)
    p = thruster_power(60.0, 1.2)
    assert 150.0 < p < 250.0
    assert thruster_power(60.0, 1.2) < thruster_power(120.0, 1.2)
    assert thruster_power(-60.0, 0.0) == thruster_power(60.0, 0.0) > 0
    volts = []
    for _ in range(600):
        volts.append(b.step(60.0, 60.0, 1.2, 6.0))  # one hour
    assert np.all(np.diff(volts[1:]) <= 1e-12)
    # Coulomb counting: the charge drawn is the energy over the (falling) pack voltage
    energy_wh = (2 * p + b.params.hotel_power) * 1.0
    expected_soc = 1.0 - energy_wh / float(np.mean(volts)) / b.params.capacity_ah
    assert b.soc == pytest.approx(expected_soc, abs=1e-4)
    assert 0.9 < b.soc < 0.97
    empty = Battery(BatteryParams(initial_soc=0.001))
    for _ in range(100):
        empty.step(150.0, 150.0, 0.0, 10.0)
    assert empty.soc == 0.0 and empty.depleted
    assert empty.voltage < 14 * 3.0
