"""Cross (tie) lines: the mission option adds lines across the main lines, after them,
and the closed loop runs them to the end (issue 14: main minus cross at crossings)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from morvarid_guidance.closed_loop import run_closed_loop
from morvarid_guidance.line_stats import line_statistics
from morvarid_guidance.mission import MissionError, load_mission
from morvarid_guidance.planner import Plan, plan_survey
from morvarid_guidance.planner_node import resolve_mission_file


def test_cross_lines_are_planned_across_the_main_lines_and_survive_json():
    m = load_mission(resolve_mission_file("caspian_field_cross.yaml"))
    assert m.cross_lines == 2
    plan = plan_survey(m)
    main = [ln for ln in plan.lines if not ln.cross]
    cross = [ln for ln in plan.lines if ln.cross]
    assert len(main) == 3 and len(cross) == 2
    for ln in cross:
        # North-South across the East-West lines, the area's full width (0..50 m North)
        assert abs(math.cos(ln.heading)) < 1e-6
        assert ln.length == pytest.approx(50.0, abs=0.01)
    assert sorted(round(float(ln.start[0]), 3) for ln in cross) == [50.0, 100.0]
    # run after the main lines, path points at most point_spacing apart
    kinds = [(s.kind, s.line) for s in plan.segments]
    first_cross = min(i for i, (k, li) in enumerate(kinds) if k == "line" and li >= 3)
    assert all(li < 3 for k, li in kinds[:first_cross] if k == "line")
    steps = np.hypot(*np.diff(plan.points, axis=0).T)
    assert steps.max() <= m.point_spacing + 1e-6
    back = Plan.from_json(plan.to_json())
    assert [ln.cross for ln in back.lines] == [False] * 3 + [True] * 2
    # without the option: the plan of the plain mission
    plain = plan_survey(dataclasses.replace(m, cross_lines=0))
    assert len(plain.lines) == 3 and not any(ln.cross for ln in plain.lines)


def test_cross_lines_option_is_checked():
    m = load_mission(resolve_mission_file("caspian_field_cross.yaml"))
    with pytest.raises(MissionError, match="cross_lines"):
        dataclasses.replace(m, cross_lines=-1).validate()


def test_closed_loop_runs_the_cross_lines_to_the_end():
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field_cross.yaml")))
    run = run_closed_loop(plan, "alos")
    assert run.done_time is not None
    lines = np.where(run.segment_code == 2, run.line, -1)
    st = line_statistics(run.xy, plan, lines, skip_start=10.0)
    assert {3, 4} <= {int(k) for k in np.unique(lines) if k >= 0}
    # the cross lines are held too (the first starts after a sharp way on: 0.34 m RMS)
    assert all(s.rmse < 0.5 for s in st), st
