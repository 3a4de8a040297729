"""planner.excitation_plan: the identification manoeuvres as missions inside the area."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_guidance.closed_loop import run_closed_loop
from morvarid_guidance.mission import Mission, MissionError
from morvarid_guidance.planner import Plan, _inside, excitation_plan

AREA = Mission(corners=((0, 0), (150, 0), (150, 60), (0, 60)), line_spacing=25, frame="enu")


def test_zigzag_legs_alternate_20_deg_about_the_line_direction_inside_the_area():
    p = excitation_plan(AREA, "zigzag")
    assert _inside(p.points, p.area)
    heads = [math.degrees(ln.heading) for ln in p.lines]
    assert heads == pytest.approx([20.0, -20.0] * 3)
    assert all(ln.length == pytest.approx(20.0) for ln in p.lines)
    assert p.extra["excitation"] == "zigzag"
    assert Plan.from_json(p.to_json()).points.shape == p.points.shape  # publishable


def test_circles_are_a_full_turn_each_way():
    p = excitation_plan(AREA, "circles", radius=10.0)
    assert _inside(p.points, p.area)
    kinds = [s.kind for s in p.segments]
    assert kinds == ["lead_in", "turn", "turn"]
    d = np.diff(p.points, axis=0)
    h = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    first, second = p.segments[1], p.segments[2]
    assert h[first.last - 1] - h[first.first] == pytest.approx(2 * math.pi, abs=0.2)
    assert h[second.last - 1] - h[second.first] == pytest.approx(-2 * math.pi, abs=0.2)


def test_an_excitation_that_does_not_fit_is_refused():
    with pytest.raises(MissionError, match="does not fit"):
        excitation_plan(AREA, "circles", radius=40.0)
    with pytest.raises(MissionError, match="excitation must be"):
        excitation_plan(AREA, "spiral")


def test_the_closed_loop_runs_the_excitation_missions():
    z = run_closed_loop(excitation_plan(AREA, "zigzag"), "alos")
    psi = np.degrees(np.unwrap(z.states[:, 2]))
    assert z.state_code[-1] == 3  # complete
    assert psi.max() > 15.0 and psi.min() < -15.0
    c = run_closed_loop(excitation_plan(AREA, "circles"), "alos")
    psi = np.degrees(np.unwrap(c.states[:, 2]))
    assert c.state_code[-1] == 3
    assert psi.max() - psi[0] > 300.0 and psi.max() - psi[-1] > 300.0


def test_a_mission_option_asks_the_planner_for_the_excitation():
    from morvarid_guidance.mission import mission_from_dict
    from morvarid_guidance.planner import plan_survey

    d = {"frame": "enu", "corners": [[0, 0], [150, 0], [150, 60], [0, 60]],
         "line_spacing": 25, "excitation": "zigzag"}  # fmt: skip
    p = plan_survey(mission_from_dict(d))
    assert p.extra["excitation"] == "zigzag" and len(p.lines) == 6
    d["excitation"] = "bogus"
    with pytest.raises(MissionError):
        plan_survey(mission_from_dict(d))
    del d["excitation"]
    assert "excitation" not in plan_survey(mission_from_dict(d)).extra
