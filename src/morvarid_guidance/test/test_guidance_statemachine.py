"""Guidance state machine (pure): idle, start at the nearest point, transit, progress, hold."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_guidance.guidance import Guidance, GuidanceConfig
from morvarid_guidance.mission import Mission, load_mission
from morvarid_guidance.planner import Plan, plan_survey
from morvarid_guidance.planner_node import resolve_mission_file

PLAN = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))


def test_idle_without_a_plan_outputs_zero():
    g = Guidance()
    out = g.update(0.0, [1.0, 2.0, 0.3, 1.0, 0.0, 0.1])
    assert out.state == "idle" and out.tau_u == 0.0 and out.tau_r == 0.0


def test_a_boat_on_the_first_line_starts_at_the_nearest_point():
    g = Guidance()
    g.set_plan(Plan.from_json(PLAN.to_json()), [60.3, 0.8, 0.0, 1.1, 0.0, 0.0])
    assert g.state == "running"
    out = g.update(0.0, [60.3, 0.8, 0.0, 1.1, 0.0, 0.0])
    p = out.progress
    assert p["line"] == 1 and p["lines"] == 3 and p["segment"] == "line"
    assert p["state"] == "running" and p["cte"] == pytest.approx(0.8, abs=1e-3)
    assert p["fraction"] == pytest.approx(70.3 / PLAN.length, abs=2e-3)  # 10 m lead-in
    assert set(p) == {
        "line",
        "lines",
        "fraction",
        "segment",
        "state",
        "cte",
        "remaining_m",
        "speed",
        "time_left_s",
        "avoiding",
        "encounter",
        "gaps",
    }
    # the planned time at the profile's speeds: slower than the mission speed in turns
    rem = p["remaining_m"]
    assert rem / 1.1 < p["time_left_s"] < rem / 0.3
    assert out.tau_r < 0  # 0.8 m to port: turn to starboard
    assert out.tau_u == pytest.approx(108.4, abs=1.0)  # the hull's damping at 1.1 m/s


def test_a_far_boat_transits_and_joins_the_lead_in_from_behind():
    g = Guidance()
    g.set_plan(PLAN, [-60.0, -40.0, 0.0, 0.0, 0.0, 0.0])
    assert g.state == "transit"
    out = g.update(0.0, [-60.0, -40.0, 0.0, 0.0, 0.0, 0.0])
    assert out.progress["state"] == "transit" and out.progress["line"] == 1
    assert out.progress["fraction"] == 0.0
    tr = g.track
    run_up = tr.points[g._n_transit - 1]  # the last transit point, just behind the lead-in
    assert run_up[1] == pytest.approx(0.0, abs=1e-3) and run_up[0] < PLAN.points[0][0]
    # heading toward the transit leg, not the far first line
    bearing = math.atan2(tr.points[1][1] + 40.0, tr.points[1][0] + 60.0)
    assert out.psi_d == pytest.approx(bearing, abs=0.05)


@pytest.mark.parametrize("alg", ["search_ball", "los", "ilos", "alos"])
def test_every_algorithm_steers_back_toward_the_line(alg):
    g = Guidance(replace(GuidanceConfig(), algorithm=alg))
    g.set_plan(PLAN, [40.0, -2.0, 0.0, 1.1, 0.0, 0.0])
    out = g.update(0.0, [40.0, -2.0, 0.0, 1.1, 0.0, 0.0])
    assert out.e == pytest.approx(-2.0, abs=1e-3) and out.tau_r > 0  # starboard of it: turn to port
    g.set_plan(PLAN, [40.0, 2.0, 0.0, 1.1, 0.0, 0.0])
    assert g.update(0.0, [40.0, 2.0, 0.0, 1.1, 0.0, 0.0]).tau_r < 0


def test_turns_and_the_end_of_the_path():
    g = Guidance()
    g.set_plan(PLAN, [158.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    g.update(0.0, [158.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    g._hint = 171 - g._plan_start  # the turn starts at plan point 170
    out = g.update(0.1, [172.5, 12.5, math.pi / 2, 0.7, 0.0, 0.056])  # mid-turn
    assert out.segment == "turn" and out.progress["line"] == 2  # the line coming next
    assert out.u_d == pytest.approx(math.sqrt(0.04 * 12.5), abs=0.05)  # slowed in the turn
    # complete: at the end of the last lead-out, then stop and hold
    end = PLAN.points[-1]
    g2 = Guidance()
    g2.set_plan(PLAN)
    g2._hint = len(PLAN.points) - 3  # progress near the end of the last lead-out
    out = g2.update(0.0, [end[0] - 0.5, end[1], 0.0, 0.2, 0.0, 0.0])
    assert out.state == "complete" and out.progress["fraction"] == 1.0
    assert out.progress["segment"] == "hold" and out.progress["line"] == 3
    assert out.u_d == 0.0 and out.tau_u < 0  # inside the hold radius: brake
    t = 0.0
    for _ in range(100):
        t += 0.1
        g2.update(t, [end[0] - 0.4, end[1], 0.0, 0.0, 0.0, 0.0])
    assert g2.done  # stopped for complete_hold_s (5 s)


def test_hold_approaches_from_outside_and_backs_up_to_a_point_close_behind():
    m = Mission(
        corners=((0, 0), (50, 0), (50, 20), (0, 20)),
        line_spacing=20.0,
        frame="enu",
        lead_out=0.0,
    )
    plan = plan_survey(m)
    end = plan.points[-1]
    g = Guidance()
    g.set_plan(plan, [end[0], end[1], math.pi, 0.0, 0.0, 0.0])
    g.state = "complete"
    ahead = g.update(0.0, [end[0] + 4.0, end[1], math.pi, 0.0, 0.0, 0.0])  # point ahead
    assert ahead.u_d > 0 and ahead.psi_d == pytest.approx(math.pi)
    behind = g.update(0.1, [end[0] - 3.0, end[1], math.pi, 0.0, 0.0, 0.0])  # point behind
    assert behind.u_d < 0 and abs(math.remainder(behind.psi_d - math.pi, 2 * math.pi)) < 1e-6


def test_config_refuses_bad_values():
    for bad in (
        {"algorithm": "pid"},
        {"lookahead": 0.0},
        {"sb_radius": -1.0},
        {"tau_u_min": 10.0},
        {"sb_max_points": 0},
        {"hull": "dinghy"},
    ):
        with pytest.raises(ValueError):
            replace(GuidanceConfig(), **bad).validate()


def test_plan_without_state_starts_at_the_path_start():
    g = Guidance()
    g.set_plan(PLAN)
    assert g.state == "running" and np.allclose(g.track.points[0], PLAN.points[0])
