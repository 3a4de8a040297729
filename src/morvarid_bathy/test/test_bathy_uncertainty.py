"""TPU at 95 % as S-44 defines it, the order table, and a Monte Carlo calibration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_bathy import s44, uncertainty


def test_s44_ed6_table1_in_one_place():
    special = s44.order("Special")
    assert (special.tvu_a, special.tvu_b, special.thu_c) == (0.25, 0.0075, 2.0)
    assert s44.order("Exclusive").tvu(0.0) == pytest.approx(0.15)
    assert special.tvu(10.0) == pytest.approx(math.hypot(0.25, 0.075))
    assert s44.order("1a").thu(10.0) == pytest.approx(5.5)
    assert s44.order("2").thu(10.0) == pytest.approx(21.0)
    assert s44.order("1b").coverage == 0.05 and s44.order("1a").coverage == 1.0
    assert [o.name for o in s44.ORDERS] == ["Exclusive", "Special", "1a", "1b", "2"]
    with pytest.raises(KeyError):
        s44.order("3")


def test_95_percent_factors():
    assert s44.vertical_95(1.0) == pytest.approx(1.96)
    assert s44.horizontal_95(1.0) == pytest.approx(math.sqrt(-2 * math.log(0.05)))
    assert s44.horizontal_95(1.0) == pytest.approx(2.45, abs=0.005)


def test_position_sigma_is_the_larger_axis_of_the_ellipse():
    s = uncertainty.position_sigma(np.array([4.0]), np.array([1.0]), np.array([0.0]), 9.0)
    assert s[0] == pytest.approx(2.0)
    s = uncertainty.position_sigma(np.array([2.0]), np.array([2.0]), np.array([1.0]), 9.0)
    assert s[0] == pytest.approx(math.sqrt(3.0))
    s = uncertainty.position_sigma(np.array([np.nan]), np.array([np.nan]), np.array([0.0]), 9.0)
    assert s[0] == 9.0  # no covariance: the a-priori budget


def test_shares_and_order_met():
    d = np.full(100, 10.0)
    tvu = np.full(100, 0.2)
    tvu[:3] = 0.4  # 97 % within Special (0.261 at 10 m), all within 1a
    thu = np.full(100, 1.5)
    share = s44.shares(d, tvu, thu)
    assert share["Special"]["tvu"] == pytest.approx(0.97)
    assert share["Exclusive"]["tvu"] == 0.0
    assert s44.order_met(share, "tvu") == "Special"
    assert s44.order_met(share, "thu") == "Special"  # 1.5 m <= 2 m, > 1 m (Exclusive)


def test_reported_tvu_and_thu_hold_95_percent_of_errors_drawn_from_their_budget():
    """Monte Carlo: errors drawn from the same parts the budget names land inside the
    reported 95 % TVU and THU 95 % of the time (within the sampling error)."""
    rng = np.random.default_rng(4)
    n = 200_000
    d = rng.uniform(2.0, 30.0, n)
    kw = dict(a=0.03, b=0.002, sigma_c=0.8, c=1480.0, draft=0.02, squat=0.01, heave=0.05,
              water_level=0.03)  # fmt: skip
    sig_v, parts = uncertainty.vertical_sigma(d, **kw)
    err_v = sum(p * rng.standard_normal(n) for p in parts.values())
    inside = np.mean(np.abs(err_v) <= uncertainty.tvu95(sig_v))
    assert 0.945 < inside < 0.955
    # horizontal: a circular pose error of 0.7 m per axis, the heading error across the
    # 0.6 m lever arm, the latency along the heading, the lever-arm survey on both axes
    yaw = rng.uniform(-np.pi, np.pi, n)
    sig_h, hparts = uncertainty.horizontal_sigma(
        var_x=np.full(n, 0.49), var_y=np.full(n, 0.49), cov_xy=np.zeros(n), fallback=1.0,
        yaw=yaw, lever_x=0.0, lever_y=0.6, sigma_yaw=np.full(n, 0.01), lever_sigma=0.02,
        speed=np.full(n, 1.1), sigma_latency=0.01,
    )  # fmt: skip
    w = rng.standard_normal((5, n))
    hx, hy = -np.cos(yaw) * 0.6, -np.sin(yaw) * 0.6  # d(R(yaw) lever)/d yaw
    ex = 0.7 * w[0] + 0.01 * w[2] * hx + 0.011 * w[3] * np.cos(yaw) + 0.02 * w[4]
    ey = 0.7 * w[1] + 0.01 * w[2] * hy + 0.011 * w[3] * np.sin(yaw) + 0.02 * rng.standard_normal(n)
    assert hparts["heading"][0] == pytest.approx(0.006)
    inside_h = np.mean(np.hypot(ex, ey) <= uncertainty.thu95(sig_h))
    assert 0.945 < inside_h < 0.955
