"""The guidance with the estimator's water current, and the transit to the first line.

Issue 12: in a 0.2 m/s current across the lines the first line was lost in every graph
run. Two causes in the guidance (pure, no ROS here):
- the hull-model feed-forwards took the odometry's velocities over ground for the
  velocities through the water: holding the line crabbed 10.5 deg into the current, the
  Munk moment's feed-forward was off by about 160 N m, a 10 deg heading error that
  ILOS/ALOS had to learn as crab (21 deg instead of 11) on the first line;
- line 1 started from the crab learnt on the first transit leg (117 deg away, inflated
  by the above) turned into its direction, and the whole transit was booked under that
  leg's direction, so a crab learnt on the run-up was turned the wrong way. Now each
  transit leg is a straight of its own and the run-up starts from the current's crab.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from morvarid_guidance.guidance import Guidance, GuidanceConfig
from morvarid_guidance.mission import load_mission
from morvarid_guidance.planner import plan_survey
from morvarid_guidance.planner_node import resolve_mission_file

PLAN = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
U = 1.1
CREST = math.asin(0.2 / U)  # crab into a 0.2 m/s current across a 1.1 m/s line


def _on_line_crabbed(g: Guidance) -> list[float]:
    """On line 1 (W->E, heading 0 at y = 0), 60 m along, on the line, heading CREST to
    starboard into a 0.2 m/s current toward the North, course over ground along it."""
    psi = -CREST
    u, v = U * math.cos(psi), -U * math.sin(psi)  # body velocity over ground (1.1, 0) ENU
    return [60.0, 0.0, psi, u, v, 0.0]


@pytest.mark.parametrize("alg", ["ilos", "alos"])
def test_feedforwards_use_the_velocity_through_the_water(alg):
    cfg = replace(GuidanceConfig(), algorithm=alg)
    s = _on_line_crabbed(Guidance(cfg))
    taus = {}
    for name, cur in (("still", None), ("current", (0.0, 0.2, 0.01))):
        g = Guidance(cfg)
        if cur is not None:
            g.set_water_current(*cur)
        g.set_plan(PLAN, s)
        g.update(0.0, s)  # the first update starts the line (warm start)
        g._law().set_crab(CREST)  # the crab that holds the line: no heading error
        out = g.update(0.1, s)
        assert out.segment == "line" and out.e == pytest.approx(0.0, abs=1e-4)
        assert out.psi_d == pytest.approx(-CREST, abs=1e-4)
        taus[name] = out
    # through the water the boat has (almost) no sway: no Munk moment to feed forward;
    # over ground its sway is 0.2 m/s and the feed-forward saturates the yaw moment
    assert abs(taus["current"].tau_r) < 15.0
    assert abs(taus["still"].tau_r) > 100.0
    # the surge damping at the speed through the water, not over ground: heading partly
    # into the current, the hull goes 0.2 sin(CREST) = 0.036 m/s faster through it
    g = Guidance()
    uc = 0.2 * math.sin(-CREST)
    ff = g.speed_ctl.feedforward(U - uc) - g.speed_ctl.feedforward(U)
    assert ff > 3.0
    assert taus["current"].tau_u - taus["still"].tau_u == pytest.approx(ff, rel=0.05)


def test_a_current_estimate_not_yet_converged_is_not_used():
    g = Guidance()
    g.set_water_current(0.0, 0.2, 0.2)  # sigma 0.2 m/s > current_max_sigma
    assert g.water_current is None
    g.set_water_current(0.0, 0.2, 0.01)
    assert g.water_current == pytest.approx([0.0, 0.2])
    g.set_water_current(None, None)
    assert g.water_current is None
    g.set_water_current(float("nan"), 0.2, 0.01)
    assert g.water_current is None
    off = Guidance(replace(GuidanceConfig(), current_max_sigma=0.0))
    off.set_water_current(0.0, 0.2, 0.01)
    assert off.water_current is None


def test_the_first_line_starts_with_the_crab_of_the_current():
    g = Guidance()
    g.set_water_current(0.0, 0.2, 0.01)
    s = _on_line_crabbed(g)
    g.set_plan(PLAN, s)
    g.update(0.0, s)
    assert g._law().crab == pytest.approx(CREST, abs=1e-9)
    # without an estimate and no line run yet: no crab to start from
    g = Guidance()
    g.set_plan(PLAN, s)
    g.update(0.0, s)
    assert g._law().crab == 0.0


def _transit_from_the_sim_start(alg: str, current) -> tuple[Guidance, object, object, float]:
    g = Guidance(replace(GuidanceConfig(), algorithm=alg))
    if current is not None:
        g.set_water_current(*current)
    start = [-20.0, -12.0, 0.4, 0.0, 0.0, 0.0]  # the sim profile's start
    g.set_plan(plan_survey(load_mission(resolve_mission_file("caspian_field.yaml"))), start)
    assert g.state == "transit"
    tr = g.track
    a = tr.points[0]
    b = tr.points[g._n_transit - 16]  # the run-up point (16 m behind the lead-in)
    leg = math.atan2(b[1] - a[1], b[0] - a[0])
    # a sharp corner onto the run-up (117 deg)
    assert abs(math.remainder(leg - tr.angle[g._n_transit], 2 * math.pi)) > 1.5
    # along the first leg, 1 m to starboard of it: the law adapts there
    t = 0.0
    n = (-math.sin(leg), math.cos(leg))
    for k in range(100):
        f = 0.2 + 0.005 * k
        p = [a[0] + f * (b[0] - a[0]) - n[0], a[1] + f * (b[1] - a[1]) - n[1]]
        t += 0.1
        assert g.update(t, [p[0], p[1], leg, U, 0.0, 0.0]).segment == "transit"
    return g, tr, b, t


@pytest.mark.parametrize("alg", ["ilos", "alos"])
def test_the_crab_of_the_leg_before_the_run_up_stays_with_that_leg(alg):
    # with a current estimate: the run-up starts with the current's crab for its direction
    g, tr, b, t = _transit_from_the_sim_start(alg, (0.0, 0.2, 0.01))
    assert g._law().crab != 0.0  # learnt on the first leg
    ru = tr.points[g._n_transit - 8]
    assert g.update(t + 0.1, [ru[0], ru[1], 0.0, U, 0.0, 0.0]).segment == "transit"
    assert g._law().crab == pytest.approx(CREST, abs=1e-9)
    # without one: the crab learnt on the run-up carries into the lead-in (the same
    # direction), not turned as if it had been learnt on the first leg (the old
    # bookkeeping gave the lead-in asin(sin(c) cos(117 deg)): the opposite sign)
    g, tr, b, t = _transit_from_the_sim_start(alg, None)
    g.update(t + 0.1, [ru[0], ru[1], 0.0, U, 0.0, 0.0])
    g._law().set_crab(0.15)  # as if learnt on the run-up
    li = tr.points[g._n_transit + 3]
    out = g.update(t + 0.2, [li[0], li[1], 0.0, U, 0.0, 0.0])
    assert out.segment == "lead_in"
    assert g._law().crab == pytest.approx(0.15, abs=1e-9)


def test_a_boat_near_the_start_but_far_to_the_side_gets_the_run_up():
    # the sim profile's start is 15.6 m from the path start (transit_distance 15 m) and
    # 12 m to the side of it; an estimate 0.8 m nearer used to start the lead-in 11.5 m
    # off without a run-up. Both now get the same transit.
    for start in ([-20.0, -12.0, 0.4, 0.0, 0.0, 0.0], [-19.3, -11.5, 0.4, 0.0, 0.0, 0.0]):
        g = Guidance()
        g.set_plan(PLAN, start)
        assert g.state == "transit", start
        run_up = g.track.points[g._n_transit - 16]
        assert run_up == pytest.approx([PLAN.points[0][0] - 16.0, PLAN.points[0][1]], abs=1e-3)
    # near and beside the line by less than a lookahead: joins it directly
    g = Guidance()
    g.set_plan(PLAN, [30.0, -5.0, 0.0, 1.0, 0.0, 0.0])
    assert g.state == "running"
