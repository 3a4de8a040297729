"""The guidance laws as pure functions: search ball (eq 10-14), LOS, ILOS, ALOS, controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_common.angles import wrap_pi as wrap
from morvarid_guidance.laws import (
    ALOS,
    ILOS,
    HeadingController,
    HeadingGains,
    SearchBallGains,
    SpeedController,
    SpeedGains,
    los_heading,
    potential_direction,
    search_ball_points,
    search_ball_thrusts,
    thrusts_to_wrench,
)
from morvarid_guidance.mixer import allocate
from morvarid_guidance.path import KIND_CODES, TrackPath
from morvarid_model.params import MORVARID

LINE = np.stack([np.arange(0.0, 60.0), np.zeros(60)], axis=1)  # along East, 1 m apart


def test_los_heading():
    assert los_heading(0.0, 0.3, 8.0) == pytest.approx(0.3)
    assert los_heading(8.0, 0.0, 8.0) == pytest.approx(-math.pi / 4)  # left: turn right
    assert los_heading(-8.0, math.pi, 8.0) == pytest.approx(wrap(math.pi + math.pi / 4))
    assert los_heading(1e6, 0.0, 8.0) == pytest.approx(-math.pi / 2, abs=1e-5)


def test_ilos_integrates_a_persistent_offset_and_holds_a_crab():
    law = ILOS(lookahead=8.0, sigma=0.4)
    h0 = law.heading(1.0, 0.0, 0.1)
    for _ in range(200):
        h = law.heading(1.0, 0.0, 0.1)
    assert law.e_int > 0 and h < h0 < 0  # steers harder to starboard over time
    # e_int' = Delta e / ((e + sigma e_int)^2 + Delta^2) at the first step
    law2 = ILOS(lookahead=8.0, sigma=0.4)
    law2.heading(2.0, 0.0, 0.5)
    assert law2.e_int == pytest.approx(0.5 * 8.0 * 2.0 / (4.0 + 64.0))
    law2.set_crab(math.radians(10))
    assert law2.crab == pytest.approx(math.radians(10))
    assert law2.heading(0.0, 0.0, 0.1, adapt=False) == pytest.approx(-math.radians(10))


def test_alos_adapts_the_crab_and_projects_it():
    law = ALOS(lookahead=5.0, gamma=0.01, beta_max=math.radians(20))
    law.heading(3.0, 0.0, 1.0)
    assert law.beta_hat == pytest.approx(0.01 * 5.0 / math.sqrt(25.0 + 9.0) * 3.0)
    for _ in range(10_000):
        law.heading(3.0, 0.0, 1.0)
    assert law.beta_hat == pytest.approx(math.radians(20))  # bounded
    law.set_crab(0.1)
    assert law.heading(0.0, 1.0, 0.1, adapt=False) == pytest.approx(0.9)


def test_search_ball_uses_the_farthest_points_ahead_inside_the_ball():
    idx = search_ball_points(LINE, (10.2, 0.5), start=11, radius=6.0, max_points=4)
    assert list(idx) == [13, 14, 15, 16]  # 11..16 are inside the 6 m ball, the last four
    assert np.all(np.hypot(*(LINE[idx] - (10.2, 0.5)).T) <= 6.0)
    assert list(search_ball_points(LINE, (10.2, 0.5), 11, 6.0, max_points=10)) == list(
        range(11, 17)
    )
    assert search_ball_points(LINE, (10.0, 7.0), 11, 6.0).size == 0  # off the path
    assert search_ball_points(LINE, (58.5, 0.0), 59, 6.0).tolist() == [59]  # the end
    assert search_ball_points(LINE, (70.0, 0.0), 60, 6.0).size == 0  # nothing ahead


def test_potential_direction_is_eq_10_to_13():
    p = np.array([2.0, -1.0])
    pts = np.array([[5.0, 0.0], [6.0, 0.0], [7.0, 0.5], [8.0, 1.0]])
    d = np.hypot(*(pts - p).T)  # eq 10
    alpha = np.arctan2(pts[:, 1] - p[1], pts[:, 0] - p[0])  # eq 11
    pot = 0.7 * d  # eq 12
    expect = math.atan2(np.sum(pot * np.sin(alpha)), np.sum(pot * np.cos(alpha)))  # eq 13
    assert potential_direction(p, pts, k2=0.7) == pytest.approx(expect)
    assert potential_direction(p, pts, k2=3.0) == pytest.approx(expect)  # k2 cancels
    c = pts.mean(axis=0) - p  # the direction to the points' centroid
    assert expect == pytest.approx(math.atan2(c[1], c[0]))


def test_search_ball_thrust_law_eq_14():
    g = SearchBallGains(k_z=1.0, k_delta=1.0, k_psi=3.0, force_unit=1.0)
    # right of the path (e < 0), heading along it: more starboard thrust turns to port
    delta = math.atan2(2.0, 4.0)
    tp, ts = search_ball_thrusts(-2.0, delta, 0.0, 0.0, 50.0, g)
    expect = 2.0 + math.degrees(delta)  # z1 + |delta| with z1 = |e|
    assert ts == pytest.approx(50.0 + expect) and tp == pytest.approx(50.0 - expect)
    # mirror image on the left
    tp2, ts2 = search_ball_thrusts(2.0, -delta, 0.0, 0.0, 50.0, g)
    assert (tp2, ts2) == pytest.approx((ts, tp))
    # on the path, heading 2 deg to port of it: the heading term turns back to starboard
    tp3, ts3 = search_ball_thrusts(0.0, 0.0, math.radians(2.0), 0.0, 50.0, g)
    assert tp3 - 50.0 == pytest.approx(6.0) and ts3 - 50.0 == pytest.approx(-6.0)
    # delta is taken against the path: the same geometry on an East->West line
    tp4, ts4 = search_ball_thrusts(-2.0, wrap(math.pi + delta), math.pi, math.pi, 50.0, g)
    assert (tp4, ts4) == pytest.approx((tp, ts))
    # the equivalent wrench: tau_u = T_p + T_s, tau_r = (T_s - T_p) B/2
    tu, tr = thrusts_to_wrench(tp, ts, MORVARID)
    assert tu == pytest.approx(100.0) and tr == pytest.approx(2 * expect * 0.6)
    assert allocate(tu, tr, MORVARID, 150.0, 75.0)[:2] == pytest.approx((tp, ts))
    # the yaw-rate term (an addition, off by default in SearchBallGains) opposes r
    gr = SearchBallGains(force_unit=1.0, k_r=2.0)
    tp5, ts5 = search_ball_thrusts(0.0, 0.0, 0.0, 0.0, 50.0, gr, r=math.radians(1.0))
    assert ts5 - tp5 == pytest.approx(-4.0)


def test_heading_controller_signs_feedforward_and_antiwindup():
    hc = HeadingController(HeadingGains(kp=600, ki=0, kd=900, model_ff=False), MORVARID)
    assert hc.update(0.1, 0.0, 0.0, 0.1) == pytest.approx(60.0)
    assert hc.update(0.0, 0.0, 0.05, 0.1) == pytest.approx(-45.0)  # yaw-rate damping
    assert hc.update(wrap(math.pi - 0.1), wrap(-math.pi + 0.1), 0.0, 0.1) == pytest.approx(-120)
    ff = HeadingController(HeadingGains(kp=0, ki=0, kd=0, tau_max=1e4), MORVARID)
    u, v = 1.1, 0.1
    assert ff.update(0.0, 0.0, 0.0, 0.1, 0.0, u, v) == pytest.approx(
        -(MORVARID.m11 - MORVARID.m22) * u * v
    )  # cancels the Munk moment of eq 5
    wind = HeadingController(HeadingGains(kp=600, ki=50, kd=0, i_max=40, tau_max=100), MORVARID)
    for _ in range(100):
        tau = wind.update(1.0, 0.0, 0.0, 0.1)
    assert tau == 100.0 and wind.integral == 0.0  # saturated: no integration


def test_speed_controller_feedforward_is_the_hull_damping():
    sc = SpeedController(SpeedGains(kp=0, ki=0), MORVARID)
    u = 1.1
    damping = MORVARID.du * u + MORVARID.du2 * u * u + MORVARID.du3 * u**3
    assert sc.update(u, u, 0.1) == pytest.approx(damping)
    assert damping == pytest.approx(108.4, abs=0.1)  # about 54 N per thruster at 1.1 m/s
    fb = SpeedController(SpeedGains(kp=400, ki=40, tau_min=-50), MORVARID)
    assert fb.update(0.0, 1.0, 0.1) == -50.0  # brake, limited to the reverse force


def test_track_path_projection_curvature_and_speed_profile():
    r = 12.5
    th = np.linspace(-math.pi / 2, math.pi / 2, 40)
    arc = np.stack([50 + r * np.cos(th), r + r * np.sin(th)], axis=1)
    pts = np.vstack([LINE[:51], arc[1:]])
    kinds = np.r_[np.full(50, KIND_CODES["line"]), np.full(39, KIND_CODES["turn"])]
    tp = TrackPath(pts, kinds, np.r_[np.zeros(50), -np.ones(39)])
    pr = tp.project((20.3, 1.5), hint=18)
    assert pr.index == 20 and pr.e == pytest.approx(1.5) and pr.kind == "line"
    assert tp.project((20.3, -1.5), hint=18).e == pytest.approx(-1.5)
    assert pr.s == pytest.approx(20.3) and pr.angle == pytest.approx(0.0)
    mid = tp.project((50 + 10.0, r), hint=65)
    assert mid.kind == "turn" and mid.curvature == pytest.approx(1.0 / r, rel=0.01)
    assert mid.e == pytest.approx(2.5, abs=0.05)  # inside the left turn = port
    assert mid.angle == pytest.approx(math.pi / 2, abs=0.05)
    prof = tp.speed_profile(1.1, 0.04, 0.3, 0.05, 0.2)
    assert prof[10] == pytest.approx(1.1)
    assert prof[70] == pytest.approx(math.sqrt(0.04 * r), rel=0.02)  # slower in the turn
    assert prof[-1] == pytest.approx(0.2)
    assert np.all(np.diff(prof[:51]) <= 1e-12)  # braking before the turn
    # the window never lets the projection jump back to an earlier part
    assert tp.project((0.0, 0.0), hint=80).index >= 78
