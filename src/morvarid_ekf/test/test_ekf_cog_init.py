"""The EKF's start from the course over ground when no compass heading exists (a field
log without a heading sentence): simulated straight runs, made-up numbers."""

import math

import pytest
from morvarid_ekf.estimator import (
    INITIALIZED,
    STORED,
    Estimator,
    GnssFix,
    GnssVelocity,
    Heading,
)
from morvarid_ekf.model import PSI

from morvarid_ekf.config import EkfConfig


def _run(est, course_deg, speed=2.0, n=10, vel=True, t0=100.0, stop=False):
    """A boat on a straight course: a fix and a velocity each second; the outcomes
    (``stop``: up to the start)."""
    c = math.radians(course_deg)
    out = []
    for k in range(n):
        t = t0 + k
        if vel:
            out.append(est.process(GnssVelocity(t, speed * math.cos(c), speed * math.sin(c))))
        d = speed * (t - 100.0)
        out.append(est.process(GnssFix(t, d * math.cos(c), d * math.sin(c))))
        if stop and out[-1] == INITIALIZED:
            break
    return out


def test_starts_from_the_gnss_velocity_course_with_an_uncertain_heading():
    est = Estimator(EkfConfig())
    out = _run(est, 35.0, stop=True)
    assert out[-1] == INITIALIZED
    assert len(out) <= 6  # the third fix after three agreeing courses
    assert est.init_source == "course over ground"
    assert math.degrees(est.x[PSI]) == pytest.approx(35.0, abs=1.0)
    sigma = math.degrees(math.sqrt(est.P[PSI, PSI]))
    assert 25.0 < sigma  # says the heading is a guess (init_cog_sigma_deg 30)
    _run(est, 35.0, t0=106.0)
    assert math.degrees(est.x[PSI]) == pytest.approx(35.0, abs=2.0)  # and it goes on


def test_starts_from_the_track_of_the_fixes_without_velocity():
    est = Estimator(EkfConfig())
    out = _run(est, -120.0, speed=3.0, n=12, vel=False)
    assert INITIALIZED in out and est.init_source == "course over ground"
    assert math.degrees(est.x[PSI]) == pytest.approx(-120.0, abs=1.0)


def test_no_start_while_slow_or_turning_nor_when_switched_off():
    est = Estimator(EkfConfig())
    assert INITIALIZED not in _run(est, 10.0, speed=0.2)  # drifting at 0.2 m/s
    est = Estimator(EkfConfig())
    out = []
    for k in range(10):  # courses 90 deg apart each second: no agreement
        c = math.radians(90.0 * k)
        out.append(est.process(GnssVelocity(100.0 + k, 2 * math.cos(c), 2 * math.sin(c))))
        out.append(est.process(GnssFix(100.0 + k, 0.0, 0.0)))
    assert INITIALIZED not in out
    est = Estimator(EkfConfig(init_heading_from_cog=False))
    assert set(_run(est, 35.0)) == {STORED}


def test_a_compass_wins_over_the_course():
    est = Estimator(EkfConfig())
    est.process(Heading(98.0, math.radians(50.0), 1e-4))  # a compass exists: no cog start
    out = _run(est, 35.0)
    assert INITIALIZED not in out  # the compass reading is too old to start with
    est.process(Heading(110.0, math.radians(50.0), 1e-4))
    assert est.process(GnssFix(110.1, 0.0, 0.0)) == INITIALIZED
    assert est.init_source == "compass"
    assert math.degrees(est.x[PSI]) == pytest.approx(50.0, abs=0.5)
