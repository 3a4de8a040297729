"""Point stabilisation in closed loop with the simulated hull (morvarid_model.hull_sim)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_control.arbiter import Arbiter, ArbiterConfig
from morvarid_control.point_control import (
    PointControlConfig,
    PointControlMemory,
    allocate,
    point_control,
)
from morvarid_model.dynamics import tau_to_thrust
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID

DT = 0.05  # simulator step; the controller runs every second step (10 Hz)
CALM = EnvironmentParams()


def closed_loop(x0, target, duration, env, cfg):
    sim = HullSimulator(env=env, dt=DT, x0=x0)
    mem = PointControlMemory()
    dist, yaw_rate, cmds = [], [], []
    cmd = (0.0, 0.0)
    for k in range(int(duration / DT)):
        s = sim.state
        if k % 2 == 0:
            out = point_control(s, target, cfg, mem, MORVARID)
            cmd = tau_to_thrust(out.tau_u, out.tau_r, MORVARID)
        sim.step(*cmd)
        dist.append(math.hypot(s[0] - target[0], s[1] - target[1]))
        yaw_rate.append(s[5])
        cmds.append(cmd)
    return np.array(dist), np.array(yaw_rate), np.array(cmds)


CURRENT = EnvironmentParams(current_east=0.12, current_north=0.16)  # 0.2 m/s to the NE
DISTURBED = EnvironmentParams(
    current_east=0.18,
    current_north=0.24,
    gust_force=20.0,
    gust_moment=10.0,
    wave_force=10.0,
    wave_moment=5.0,
    seed=3,
)


@pytest.mark.parametrize("env", [CALM, CURRENT], ids=["calm", "current"])
def test_goes_to_a_distant_point_and_holds_within_radius_without_oscillating(env):
    cfg = PointControlConfig()
    dist, r, cmds = closed_loop([0.0, 0.0, 2.0, 0.0, 0.0, 0.0], (40.0, -25.0), 300.0, env, cfg)
    arrive = int(np.argmax(dist < cfg.radius))
    assert dist[0] > 45 and arrive > 0
    assert arrive * DT < 120.0  # 47 m at up to 1 m/s with the slow-down
    settled = arrive + int(60.0 / DT)
    assert dist[arrive:].max() < cfg.radius
    # settled: the bow no longer hunts and the thrusters hold steady
    assert np.abs(r[settled:]).max() < 0.01
    assert cmds[settled:].std(axis=0).max() < 2.0
    # it keeps station at the stand-off, bow to the point, not on top of it
    assert dist[settled:].max() < cfg.standoff + 0.5


def test_holds_within_radius_in_current_gusts_and_waves():
    cfg = PointControlConfig()
    dist, _, cmds = closed_loop([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], (0.0, 0.0), 400.0, DISTURBED, cfg)
    later = int(100.0 / DT)
    assert dist[later:].max() < cfg.radius
    assert np.isfinite(cmds).all()


def test_hold_engaged_at_survey_speed_brakes_and_comes_back():
    cfg = PointControlConfig()
    dist, r, _ = closed_loop([40.0, -25.0, 0.3, 1.3, 0.0, 0.0], (40.0, -25.0), 200.0, CURRENT, cfg)
    assert dist.max() > 2.0  # it overshoots while braking (astern thrust is weaker)...
    assert dist.max() < 12.0
    back = int(80.0 / DT)
    assert dist[back:].max() < cfg.radius  # ...and comes back
    assert np.abs(r[back + int(40 / DT) :]).max() < 0.01


def test_allocate_keeps_yaw_first_within_the_thruster_limits():
    tmax, rev = 150.0, 0.5
    for tau_u, tau_r in [(1000.0, 50.0), (-500.0, -20.0), (0.0, 900.0), (200.0, -30.0)]:
        au, ar = allocate(tau_u, tau_r, MORVARID, tmax, rev)
        tp, ts = tau_to_thrust(au, ar, MORVARID)
        assert -rev * tmax - 1e-9 <= tp <= tmax + 1e-9
        assert -rev * tmax - 1e-9 <= ts <= tmax + 1e-9
        if abs(tau_r) / (0.5 * MORVARID.thruster_sep) <= (1 + rev) * tmax:
            assert ar == pytest.approx(tau_r)  # yaw kept whole when it fits at all
    assert allocate(200.0, -30.0, MORVARID, tmax, rev) == pytest.approx((200.0, -30.0))


def test_config_validation():
    with pytest.raises(ValueError, match="radius"):
        replace(PointControlConfig(), radius=0.0).validate()
    with pytest.raises(ValueError, match="reverse_ratio"):
        replace(PointControlConfig(), reverse_ratio=2.0).validate()


def test_arbiter_gui_loss_hold_and_battery_return_in_closed_loop():
    """The arbiter's hold and return modes drive the simulated hull (EKF = truth here)."""
    a = Arbiter(ArbiterConfig())
    sim = HullSimulator(env=CURRENT, dt=DT, x0=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    t = 0.0
    modes = []
    pos = []
    for k in range(int(500.0 / DT)):
        t = k * DT
        s = sim.state
        a.odometry(t, *s, 0.5, 0.05)
        a.gnss(t, True)
        if t < 40.0:  # the office drives at 120 N per side, then the link drops
            a.thrust("gui", t, 120.0, 120.0)
        if t >= 200.0:
            a.battery(t, 46.0)  # low: return to the start point
        out = a.step(t)
        cmd = tau_to_thrust(out.tau_u, out.tau_r, MORVARID)
        sim.step(*cmd)
        modes.append(out.mode)
        pos.append(s[:2])
    pos = np.array(pos)
    modes = np.array(modes)
    gui_end = np.flatnonzero(modes == "gui").max()
    assert modes[gui_end + 1] == "hold"
    hold_point = pos[gui_end + 1]
    assert np.linalg.norm(hold_point) > 10.0  # the boat had moved away from the start
    hold = np.flatnonzero(modes == "hold")
    settle = hold[0] + int(60.0 / DT)
    held = pos[settle : hold[-1]]
    assert np.linalg.norm(held - hold_point, axis=1).max() < PointControlConfig().radius
    ret = np.flatnonzero(modes == "return")
    assert ret[0] * DT == pytest.approx(200.0 + ArbiterConfig().battery_time, abs=0.2)
    home = np.linalg.norm(pos[-int(60.0 / DT) :], axis=1)
    assert home.max() < PointControlConfig().radius  # back at the start point and holding
