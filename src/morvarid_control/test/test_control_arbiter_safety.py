"""Shallow-water back-off and the geofence in the mode arbiter, closed on the simulated
hull (pure: ``HullSimulator``, explicit time; SIMULATED)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_control.arbiter import Arbiter, ArbiterConfig
from morvarid_model.dynamics import tau_to_thrust
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID

DT = 0.05


def drive(a: Arbiter, sim: HullSimulator, t0: float, t1: float, auto=(120.0, 0.0), on_step=None):
    """The arbiter closed on the hull: odometry from the truth, its wrench to the thrusters."""
    outs = []
    t = t0
    while t < t1 - 1e-9:
        x, y, psi, u, v, r = sim.state
        a.odometry(t, x, y, psi, u, v, r, 0.5, 0.05)
        a.gnss(t, True)
        if auto is not None:
            a.command("auto", t, *auto)
        if on_step:
            on_step(a, t, sim)
        out = a.step(t)
        outs.append((t, out, sim.state.copy()))
        tp, ts = tau_to_thrust(out.tau_u, out.tau_r, MORVARID)
        sim.step(tp, ts)
        t += DT
    return outs


def test_shallow_water_back_off_brakes_reverses_along_the_track_then_holds():
    a = Arbiter(replace(ArbiterConfig(), back_off_distance=12.0))
    sim = HullSimulator(hull=MORVARID, dt=DT, x0=np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
    drive(a, sim, 0.0, 40.0)  # auto: straight East, a track recorded behind
    x_alarm = float(sim.state[0])
    assert x_alarm > 30.0 and a.mode == "auto"
    a.shallow_water(40.0, True)
    outs = drive(a, sim, 40.0, 160.0)
    modes = {o.mode for _, o, _ in outs}
    assert modes == {"back_off"}
    assert "shallow_water" in outs[-1][1].reason
    xs = np.array([s[0] for _, _, s in outs])
    # it went on a little while braking, then astern past 12 m back, and holds near it
    assert xs.max() < x_alarm + 6.0
    st = a.status(160.0)
    assert st["back_off"]["phase"] == "hold" and st["shallow_water"] is True
    target = st["back_off"]["target"]
    assert target[0] == pytest.approx(x_alarm - 12.0, abs=0.6)
    assert abs(target[1]) < 0.5  # along the track it came on
    assert math.hypot(sim.state[0] - target[0], sim.state[1] - target[1]) < 3.0
    assert abs(math.remainder(sim.state[2], 2 * math.pi)) < math.radians(30)  # stern first
    us = np.array([s[3] for _, _, s in outs])
    assert us.min() < -0.15  # it really went astern
    # deep water again, the office clears it: auto drives again
    a.shallow_water(160.0, False)
    assert a.request(160.0, {"request": "clear_failsafe"}).ok
    assert drive(a, sim, 160.0, 161.0)[-1][1].mode == "auto"
    assert a.status(161.0)["back_off"] is None


def test_geofence_puts_the_boat_in_hold_within_two_seconds_of_crossing():
    a = Arbiter(replace(ArbiterConfig(), geofence_margin=10.0))
    assert a.set_geofence([[0, -20], [60, -20], [60, 20], [0, 20]])
    # starts outside (West of the area): transits in without a failsafe, then arms
    sim = HullSimulator(hull=MORVARID, dt=DT, x0=np.array([-30.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
    crossed = []

    def watch(arb, t, s):
        if not crossed and arb.fence.distance(s.state[0], s.state[1]) > 10.0 and s.state[0] > 0:
            crossed.append(t)

    outs = drive(a, sim, 0.0, 110.0, auto=(150.0, 0.0), on_step=watch)
    assert crossed, "never crossed the fence"
    t_hold = next(t for t, o, _ in outs if o.mode == "hold")
    assert t_hold >= crossed[0] and t_hold - crossed[0] <= 2.0
    assert all(o.mode == "auto" for t, o, _ in outs if t < crossed[0])
    last = outs[-1][1]
    assert last.mode == "hold" and "geofence" in last.failsafes and "geofence" in last.reason
    st = a.status(110.0)["geofence"]
    assert st["armed"] and st["outside_m"] > 10.0 and st["margin_m"] == 10.0
    # the office cannot clear it while outside
    assert not a.request(110.0, {"request": "clear_failsafe"}).ok
    assert a.counters.failsafe_triggers["geofence"] == 1


def test_geofence_covers_the_planned_path_outside_the_area():
    a = Arbiter(replace(ArbiterConfig(), geofence_margin=5.0))
    path = [[x, 0.0] for x in range(0, 101)]  # a lead-out 40 m past the area's East edge
    assert a.set_geofence([[0, -20], [60, -20], [60, 20], [0, 20]], path)
    for x in (10.0, 90.0, 104.0):
        a.odometry(x, x, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.05)
        assert "geofence" not in a.latched, x
    a.odometry(200.0, 80.0, 10.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.05)  # 10 m off the path
    assert "geofence" in a.latched


def test_geofence_bad_area_is_counted_and_off_without_one():
    a = Arbiter()
    assert not a.set_geofence([[0, 0], [1, "x"]])
    assert a.counters.bad_geofence == 1 and a.fence is None
    a.odometry(0.0, 1e4, 1e4, 0.0, 0.0, 0.0, 0.0, 0.5, 0.05)
    assert "geofence" not in a.active_failsafes(0.0) and a.status(0.0)["geofence"] is None
    with pytest.raises(ValueError, match="shallow_water_action"):
        Arbiter(replace(ArbiterConfig(), shallow_water_action="panic"))
    with pytest.raises(ValueError, match="geofence_margin"):
        Arbiter(replace(ArbiterConfig(), geofence_margin=-1.0))
