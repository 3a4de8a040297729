"""Mixer: eq 4 inversion, saturation with yaw priority, deadband, slew rate, watchdog."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from morvarid_guidance.mixer import Mixer, MixerConfig, allocate
from morvarid_model.dynamics import thrust_to_tau
from morvarid_model.params import MORVARID

NO_SLEW = MixerConfig(slew_rate=0.0)


def test_allocation_inverts_eq_4():
    tp, ts, sat = allocate(100.0, 12.0, MORVARID, 150.0, 75.0)
    assert not sat
    tau = thrust_to_tau(tp, ts, MORVARID)
    assert tau[0] == pytest.approx(100.0) and tau[2] == pytest.approx(12.0)
    assert ts > tp  # a port (CCW) yaw moment needs more starboard thrust


@given(tau_u=st.floats(-400, 600, allow_nan=False), tau_r=st.floats(-300, 300, allow_nan=False))
def test_saturation_keeps_the_yaw_moment_when_it_can(tau_u, tau_r):
    lo, hi = -75.0, 150.0
    tp, ts, sat = allocate(tau_u, tau_r, MORVARID, hi, lo * -1)
    assert lo - 1e-9 <= tp <= hi + 1e-9 and lo - 1e-9 <= ts <= hi + 1e-9
    wanted = tau_r / (0.5 * MORVARID.thruster_sep)  # T_s - T_p
    if abs(wanted) <= hi - lo:
        assert ts - tp == pytest.approx(wanted, abs=1e-6)  # yaw priority
    else:
        assert ts - tp == pytest.approx(math.copysign(hi - lo, wanted))
    if not sat:
        assert tp + ts == pytest.approx(tau_u, abs=1e-6)


def test_yaw_priority_gives_up_surge_and_the_option_clips_per_side():
    tp, ts, sat = allocate(280.0, 60.0, MORVARID, 150.0, 75.0)  # wants 90 / 190
    assert sat and (tp, ts) == pytest.approx((50.0, 150.0))  # difference 100 kept
    tp2, ts2, _ = allocate(280.0, 60.0, MORVARID, 150.0, 75.0, yaw_priority=False)
    assert (tp2, ts2) == pytest.approx((90.0, 150.0))  # difference shrinks to 60
    tp3, ts3, _ = allocate(-300.0, 0.0, MORVARID, 150.0, 75.0)
    assert (tp3, ts3) == pytest.approx((-75.0, -75.0))  # reverse limit


def test_deadband_is_the_papers_minimum_thrust():
    m = Mixer(MixerConfig(slew_rate=0.0, min_thrust_fraction=0.2))
    assert m.deadband == pytest.approx(30.0)  # 0.2 of 150 N
    m.command(50.0, 0.0, 0.0)
    assert m.update(0.0) == (0.0, 0.0)  # 25 N per side cannot move the boat: 0
    m.command(100.0, 0.0, 0.1)
    assert m.update(0.1) == pytest.approx((50.0, 50.0))
    m.command(100.0, 20.0, 0.2)  # 33.3 / 66.7: both above 30 N
    assert m.update(0.2) == pytest.approx((50.0 - 16.667, 50.0 + 16.667), abs=1e-3)
    m.command(60.0, 6.0, 0.3)  # 25 / 35: the port side is below the minimum
    assert m.update(0.3) == pytest.approx((0.0, 35.0))


def test_slew_rate_limits_each_side():
    m = Mixer(MixerConfig(slew_rate=100.0))
    m.update(0.0)
    m.command(300.0, 0.0, 0.0)  # 150 N per side wanted
    outs = []
    for k in range(1, 21):
        m.command(300.0, 0.0, 0.1 * k)
        outs.append(m.update(0.1 * k)[0])
    assert outs[0] == pytest.approx(10.0)  # 100 N/s * 0.1 s
    assert outs[9] == pytest.approx(100.0) and outs[-1] == pytest.approx(150.0)


def test_slew_limits_rises_only_so_a_stop_is_immediate():
    m = Mixer(MixerConfig(slew_rate=100.0))
    m.update(0.0)
    for k in range(1, 31):
        m.command(300.0, 0.0, 0.1 * k)
        m.update(0.1 * k)
    assert m.output == pytest.approx((150.0, 150.0))
    m.command(0.0, 0.0, 3.1)  # stop: zero at once, no ramp down
    assert m.update(3.1) == pytest.approx((0.0, 0.0))
    m.command(100.0, 0.0, 3.2)  # back up: rises at the slew rate again
    assert m.update(3.2) == pytest.approx((10.0, 10.0))
    m.command(0.0, -300.0, 3.3)  # a reversal: through zero at once, then limited
    tp, ts = m.update(3.3)
    assert tp == pytest.approx(20.0)  # port keeps rising: 10 N more
    assert ts == pytest.approx(-10.0)  # starboard: +10 -> 0 at once, then 10 N of reverse


def test_watchdog_trips_zeroes_and_resumes_only_on_a_fresh_command():
    m = Mixer(NO_SLEW)
    assert m.status()[0] == "warn"  # nothing received yet
    m.command(100.0, 0.0, 10.0)
    assert m.update(10.2) == pytest.approx((50.0, 50.0))
    assert m.update(10.5) == pytest.approx((50.0, 50.0))  # 0.5 s: still in time
    assert m.update(10.51) == (0.0, 0.0)
    assert m.tripped and m.trips == 1 and m.status()[0] == "error"
    assert m.update(12.0) == (0.0, 0.0)  # stays zero, the old command is gone
    assert m.trips == 1
    m.command(60.0, 0.0, 12.1)  # fresh
    assert not m.tripped and m.update(12.1) == pytest.approx((30.0, 30.0))
    assert m.status()[0] == "ok"


def test_watchdog_zero_is_immediate_even_with_a_slew_limit():
    m = Mixer(MixerConfig(slew_rate=50.0))
    m.update(0.0)
    for k in range(1, 40):
        m.command(200.0, 0.0, 0.1 * k)
        m.update(0.1 * k)
    assert m.output[0] == pytest.approx(100.0)
    assert m.update(3.9 + 0.6) == (0.0, 0.0)


def test_non_finite_commands_are_refused_and_counted():
    m = Mixer(NO_SLEW)
    m.command(100.0, 0.0, 0.0)
    assert not m.command(math.nan, 0.0, 0.1)
    assert not m.command(10.0, math.inf, 0.2)
    assert m.rejected == 2 and m.status()[0] == "warn"
    assert m.update(0.3) == pytest.approx((50.0, 50.0))  # the last good one stays
    assert m.update(0.6) == (0.0, 0.0)  # and the watchdog still runs on it


def test_config_validation():
    for bad in (
        {"max_thrust": 0.0},
        {"reverse_limit": -1.0},
        {"min_thrust_fraction": 1.0},
        {"watchdog_timeout": 0.0},
        {"hull": "yacht"},
    ):
        with pytest.raises(ValueError):
            MixerConfig(**bad).validate()
