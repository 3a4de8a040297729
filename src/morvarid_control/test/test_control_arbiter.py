"""Mode arbiter: priorities, time-outs, failsafes and office requests (pure, explicit time)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from morvarid_control.arbiter import Arbiter, ArbiterConfig
from morvarid_model.dynamics import thrust_to_tau
from morvarid_model.params import MORVARID

DT = 0.05
# navigation healthy unless a test says otherwise
BASE = ArbiterConfig()


def feed_nav(a: Arbiter, t: float, x=0.0, y=0.0, psi=0.0, pos_std=0.5, yaw_std=0.05):
    a.odometry(t, x, y, psi, 0.0, 0.0, 0.0, pos_std, yaw_std)
    a.gnss(t, True)


def run(a: Arbiter, t0: float, t1: float, sources=(), nav=True, wrench=None, on_step=None):
    """Step from t0 to t1 with the given sources publishing every step; return outputs."""
    outs = []
    n = int(round((t1 - t0) / DT))
    for k in range(n + 1):
        t = t0 + k * DT
        for s in sources:
            w = (wrench or {}).get(s, (10.0 * (1 + ["manual", "rc", "gui", "auto"].index(s)), 1.0))
            a.command(s, t, *w)
        if nav:
            feed_nav(a, t)
        if on_step:
            on_step(a, t)
        outs.append((t, a.step(t)))
    return outs


def test_priority_order_and_wrench_of_the_winner():
    a = Arbiter(BASE)
    out = run(a, 0.0, 0.5, sources=("auto", "gui", "rc", "manual"))[-1][1]
    assert out.mode == "manual" and out.tau_u == pytest.approx(10.0)
    out = run(a, 0.55, 1.5, sources=("auto", "gui", "rc"))[-1][1]
    assert out.mode == "rc" and out.tau_u == pytest.approx(20.0)
    out = run(a, 3.05, 4.0, sources=("auto", "gui"))[-1][1]
    assert out.mode == "gui" and out.tau_u == pytest.approx(30.0)
    a.request(4.0, {"request": "set_mode", "mode": "auto"})  # the office releases gui
    out = run(a, 4.05, 5.0, sources=("auto", "gui"))[-1][1]
    assert out.mode == "auto" and out.tau_u == pytest.approx(40.0)
    # every switch is recorded with a reason
    modes = [s.mode for s in a.switches]
    assert modes[:4] == ["manual", "rc", "gui", "auto"]
    assert all(s.reason for s in a.switches)


def test_rc_overrides_auto_and_auto_resumes_when_rc_goes_quiet():
    a = Arbiter(BASE)
    assert run(a, 0.0, 1.0, sources=("auto",))[-1][1].mode == "auto"
    assert run(a, 1.05, 3.0, sources=("auto", "rc"))[-1][1].mode == "rc"
    outs = run(a, 3.05, 6.0, sources=("auto",))
    rc_until = max(t for t, o in outs if o.mode == "rc")
    assert 3.0 + BASE.rc_timeout - DT <= rc_until <= 3.0 + BASE.rc_timeout + 1e-9
    assert outs[-1][1].mode == "auto" and outs[-1][1].tau_u == pytest.approx(40.0)
    assert not outs[-1][1].failsafes


def test_guidance_lost_gives_zero_thrust_within_its_timeout():
    a = Arbiter(BASE)
    run(a, 0.0, 1.0, sources=("auto",))
    outs = run(a, 1.05, 2.0)
    first_stop = min(t for t, o in outs if o.mode == "stop")
    assert first_stop - 1.0 <= BASE.auto_timeout + DT + 1e-9 < 0.5
    assert all(o.tau_u == 0.0 and o.tau_r == 0.0 for t, o in outs if t >= first_stop)


@pytest.mark.parametrize("action", ["hold", "stop", "continue"])
def test_gui_link_loss_triggers_the_configured_action_within_its_timeout(action):
    a = Arbiter(replace(BASE, gui_loss_action=action))
    run(a, 0.0, 2.0, sources=("auto", "gui"))
    outs = run(a, 2.05, 5.0, sources=("auto",))
    switch = next(t for t, o in outs if o.mode != "gui")
    assert switch - 2.0 == pytest.approx(BASE.gui_timeout + DT, abs=DT + 1e-9)
    expect = {"hold": "hold", "stop": "stop", "continue": "auto"}[action]
    assert all(o.mode == expect for t, o in outs if t >= switch)
    if action != "continue":
        assert "gui_lost" in outs[-1][1].failsafes
        # latched until gui is back (or the office asks)
        out = run(a, 5.05, 5.5, sources=("auto", "gui"))[-1][1]
        assert out.mode == "gui" and "gui_lost" not in out.failsafes


def test_hold_point_is_where_the_failsafe_found_the_boat_and_it_drives_back():
    a = Arbiter(BASE)
    run(a, 0.0, 1.0, sources=("gui",))
    t = 1.0
    feed_nav(a, t, x=10.0, y=5.0)
    for _ in range(40):
        t += DT
        feed_nav(a, t, x=10.0, y=5.0)
        out = a.step(t)
    assert out.mode == "hold" and a.hold_point == (10.0, 5.0)
    # pushed 20 m east of the hold point, bow west (towards it): it drives ahead
    feed_nav(a, t + DT, x=30.0, y=5.0, psi=math.pi)
    out = a.step(t + DT)
    assert out.mode == "hold" and out.tau_u > 0


def test_every_source_lost_uses_no_source_action_after_its_timeout():
    a = Arbiter(replace(BASE, no_source_action="hold"))
    run(a, 0.0, 1.0, sources=("auto",))
    outs = run(a, 1.05, 4.0)
    assert outs[0][1].mode == "auto"
    stop_phase = [o.mode for t, o in outs if 1.0 + BASE.auto_timeout + DT < t < 1.0 + 1.5]
    assert set(stop_phase) == {"stop"}
    hold_from = min(t for t, o in outs if o.mode == "hold")
    assert hold_from - 1.0 == pytest.approx(BASE.auto_timeout + BASE.no_source_timeout, abs=2 * DT)
    assert "no_source" in outs[-1][1].failsafes
    # a fresh start with nothing ever live is not a failsafe
    b = Arbiter(replace(BASE, no_source_action="hold"))
    outs = run(b, 0.0, 5.0)
    assert {o.mode for _, o in outs} == {"stop"} and not outs[-1][1].failsafes


def test_ekf_covariance_beyond_bound_for_1s_stops_auto_and_recovers():
    a = Arbiter(BASE)
    run(a, 0.0, 1.0, sources=("auto",))

    def bad_nav(a, t):
        a.odometry(t, 0, 0, 0, 0, 0, 0, BASE.ekf_max_pos_std * 2, 0.05)

    outs = run(a, 1.05, 3.0, sources=("auto",), nav=False, on_step=bad_nav)
    stop_t = min(t for t, o in outs if o.mode == "stop")
    assert stop_t - 1.05 == pytest.approx(BASE.ekf_bad_time, abs=DT + 1e-9)
    assert "ekf" in outs[-1][1].failsafes and "position std" in outs[-1][1].reason
    outs = run(a, 3.05, 6.0, sources=("auto",))
    back = min(t for t, o in outs if o.mode == "auto")
    assert back - 3.05 == pytest.approx(BASE.ekf_recover_time, abs=DT + 1e-9)


def test_short_ekf_glitch_and_rc_mode_are_not_affected():
    a = Arbiter(BASE)
    run(a, 0.0, 1.0, sources=("auto",))

    def glitch(a, t):
        a.odometry(t, 0, 0, 0, 0, 0, 0, 99.0, 0.05)

    outs = run(a, 1.05, 1.05 + 0.5, sources=("auto",), nav=False, on_step=glitch)
    assert {o.mode for _, o in outs} == {"auto"}
    outs = run(a, 1.6, 4.0, sources=("auto", "rc"), nav=False, on_step=glitch)
    assert outs[-1][1].mode == "rc"  # a person on the transmitter needs no EKF


def test_missing_odometry_and_lost_gnss_trigger_navigation_failsafes():
    a = Arbiter(BASE)
    outs = run(a, 0.0, 3.0, sources=("auto",), nav=False)
    assert outs[-1][1].mode == "stop" and "no odometry" in outs[-1][1].reason
    b = Arbiter(replace(BASE, gnss_dead_reckoning_time=2.0))

    def odom_only(a, t):
        a.odometry(t, 0, 0, 0, 0, 0, 0, 0.5, 0.05)

    run(b, 0.0, 1.0, sources=("auto",))
    outs = run(b, 1.05, 5.0, sources=("auto",), nav=False, on_step=odom_only)
    stop_t = min(t for t, o in outs if o.mode == "stop")
    assert stop_t - 1.0 == pytest.approx(2.0, abs=2 * DT)
    assert "gnss" in outs[-1][1].failsafes
    # gnss_action continue only reports it
    c = Arbiter(replace(BASE, gnss_dead_reckoning_time=2.0, gnss_action="continue"))
    run(c, 0.0, 1.0, sources=("auto",))
    outs = run(c, 1.05, 5.0, sources=("auto",), nav=False, on_step=odom_only)
    assert outs[-1][1].mode == "auto" and "gnss" in outs[-1][1].failsafes


def test_battery_low_returns_to_start_and_is_latched():
    a = Arbiter(BASE)

    def away(a, t):
        a.odometry(t, 50.0, 20.0, 0, 0, 0, 0, 0.5, 0.05)
        a.gnss(t, True)

    run(a, 0.0, 1.0, sources=("auto",))
    assert a.home == (0.0, 0.0)
    run(a, 1.05, 2.0, sources=("auto",), nav=False, on_step=away)

    def low(a, t):
        away(a, t)
        a.battery(t, BASE.battery_low_voltage - 1.0)

    outs = run(a, 2.05, 10.0, sources=("auto",), nav=False, on_step=low)
    ret_t = min(t for t, o in outs if o.mode == "return")
    assert ret_t - 2.05 == pytest.approx(BASE.battery_time, abs=DT + 1e-9)
    out = outs[-1][1]
    assert out.tau_u != 0.0 or out.tau_r != 0.0  # driving home
    # the office cannot restart the mission while the battery is low
    resp = a.request(10.0, {"request": "resume"})
    assert not resp.ok and "battery low" in resp.reason
    # voltage recovered (charging): still latched until the office resumes
    outs = run(
        a,
        10.05,
        11.0,
        sources=("auto",),
        nav=False,
        on_step=lambda a, t: (away(a, t), a.battery(t, 52.0)),
    )
    assert outs[-1][1].mode == "return"
    assert a.request(11.0, {"request": "resume"}).ok
    assert a.step(11.0).mode == "auto"


def test_battery_critical_stops_even_gui():
    a = Arbiter(BASE)

    def crit(a, t):
        feed_nav(a, t)
        a.battery(t, 40.0, 0.01)

    outs = run(a, 0.0, 8.0, sources=("gui",), nav=False, on_step=crit)
    assert outs[-1][1].mode == "stop" and "battery_critical" in outs[-1][1].failsafes
    outs = run(a, 8.05, 9.0, sources=("gui", "rc"), nav=False, on_step=crit)
    assert outs[-1][1].mode == "rc"


def test_office_requests_pause_resume_abort_and_set_mode():
    a = Arbiter(BASE)
    run(a, 0.0, 1.0, sources=("auto",))
    assert a.request(1.0, {"request": "pause"}).ok
    assert run(a, 1.05, 1.5, sources=("auto",))[-1][1].mode == "hold"
    assert a.request(1.5, {"request": "resume"}).ok
    assert run(a, 1.55, 2.0, sources=("auto",))[-1][1].mode == "auto"
    assert a.request(2.0, {"request": "abort"}).ok
    out = run(a, 2.05, 2.5, sources=("auto", "gui"))[-1][1]
    assert out.mode == "stop" and out.tau_u == 0.0
    assert not a.request(2.5, {"request": "pause"}).ok  # nothing armed
    assert a.request(2.5, {"request": "set_mode", "mode": "gui"}).ok
    assert run(a, 2.55, 3.0, sources=("auto", "gui"))[-1][1].mode == "gui"
    r = a.request(3.0, {"request": "set_mode", "mode": "rc"})
    assert not r.ok and "transmitter" in r.reason
    assert not a.request(3.0, {"request": "set_mode", "mode": "warp"}).ok
    assert not a.request(3.0, {"request": "fly"}).ok
    assert not a.request(3.0, ["not", "a", "dict"]).ok
    assert a.counters.bad_requests == 2
    assert a.request(3.0, {"request": "start"}).ok
    assert a.request(3.0, {"request": "set_mode", "mode": "return"}).ok
    assert run(a, 3.05, 3.5, sources=("auto", "gui"))[-1][1].mode == "return"


def test_auto_not_armed_at_start_waits_for_the_office():
    a = Arbiter(replace(BASE, auto_armed_at_start=False))
    out = run(a, 0.0, 1.0, sources=("auto",))[-1][1]
    assert out.mode == "stop" and out.reason == "auto not armed"
    resp = a.request(1.0, {"request": "start"})
    assert resp.ok
    assert run(a, 1.05, 1.5, sources=("auto",))[-1][1].mode == "auto"


def test_start_refused_while_ekf_is_bad():
    a = Arbiter(replace(BASE, auto_armed_at_start=False))
    run(a, 0.0, 3.0, nav=False)
    resp = a.request(3.0, {"request": "start"})
    assert not resp.ok and "EKF" in resp.reason
    assert a.counters.refused_requests == 1


def test_bad_inputs_are_counted_not_used():
    a = Arbiter(BASE)
    assert not a.command("auto", 0.0, math.nan, 0.0)
    assert not a.command("auto", 0.0, 1.0, math.inf)
    assert not a.command("pirate", 0.0, 1.0, 0.0)
    assert not a.thrust("rc", 0.0, math.nan, 1.0)
    assert not a.odometry(0.0, math.nan, 0, 0, 0, 0, 0, 1, 1)
    assert not a.odometry(0.0, 0, 0, 0, 0, 0, 0, -1.0, 1)
    assert not a.battery(0.0, math.nan)
    assert a.battery(0.0, math.nan, 0.5)  # voltage unknown, charge known: usable
    assert a.counters.bad_commands == 4
    assert a.counters.bad_odometry == 2 and a.counters.bad_battery == 1
    assert a.step(0.0).mode == "stop"


def test_thrust_pair_source_uses_eq4():
    a = Arbiter(BASE)
    feed_nav(a, 0.0)
    a.thrust("rc", 0.0, 40.0, 60.0)
    out = a.step(0.0)
    tau = thrust_to_tau(40.0, 60.0, MORVARID)
    assert out.mode == "rc"
    assert out.tau_u == pytest.approx(tau[0]) and out.tau_r == pytest.approx(tau[2])
    assert out.tau_r > 0  # more starboard thrust turns to port (CCW)


def test_clock_going_backwards_forgets_sources():
    a = Arbiter(BASE)
    run(a, 100.0, 101.0, sources=("auto",))
    out = a.step(5.0)
    assert out.mode == "stop" and a.counters.time_jumps == 1


def test_config_validation():
    with pytest.raises(ValueError, match="gui_loss_action"):
        Arbiter(replace(BASE, gui_loss_action="panic"))
    with pytest.raises(ValueError, match="rc_timeout"):
        Arbiter(replace(BASE, rc_timeout=0.0))
    with pytest.raises(ValueError, match="hull"):
        Arbiter(replace(BASE, hull="titanic"))


@pytest.mark.parametrize("action", ["stop", "hold", "back_off"])
def test_shallow_water_alarm_stops_or_holds_and_is_latched_until_it_clears(action):
    a = Arbiter(replace(BASE, shallow_water_action=action))
    assert run(a, 0.0, 1.0, sources=("auto",))[-1][1].mode == "auto"
    a.shallow_water(1.0, True)
    out = run(a, 1.05, 2.0, sources=("auto",))[-1][1]
    assert out.mode == action and "shallow_water" in out.failsafes
    assert "shallow_water" in out.reason
    # manual still takes over (a person at the boat)
    assert run(a, 2.05, 2.5, sources=("auto", "manual"))[-1][1].mode == "manual"
    # the office cannot clear it while the alarm stands
    assert not a.request(2.5, {"request": "clear_failsafe"}).ok
    a.shallow_water(3.0, False)  # deep again: still latched until the office clears it
    assert run(a, 3.05, 5.0, sources=("auto",))[-1][1].mode == action
    assert a.request(5.0, {"request": "clear_failsafe"}).ok
    assert run(a, 5.05, 6.0, sources=("auto",))[-1][1].mode == "auto"
    assert a.counters.failsafe_triggers["shallow_water"] == 1


def test_shallow_water_continue_only_counts():
    a = Arbiter(replace(BASE, shallow_water_action="continue"))
    run(a, 0.0, 1.0, sources=("auto",))
    a.shallow_water(1.0, True)
    assert run(a, 1.05, 2.0, sources=("auto",))[-1][1].mode == "auto"
    assert a.counters.failsafe_triggers["shallow_water"] == 1
    with pytest.raises(ValueError):
        Arbiter(replace(BASE, shallow_water_action="panic"))
