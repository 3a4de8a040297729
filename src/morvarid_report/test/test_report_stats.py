"""stats.py: the paper's per-line statistics and the line geometry, against hand values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from morvarid_report import stats


def test_line_stats_by_hand():
    s = stats.line_stats([-1.0, -2.0, -3.0, -6.0])
    # mean -3; deviations 2, 1, 0, -3 -> SD = sqrt(14/4); RMSE = sqrt((1+4+9+36)/4)
    assert s.n == 4
    assert (s.min, s.max, s.range) == (-6.0, -1.0, 5.0)
    assert s.mean == pytest.approx(-3.0)
    assert s.sd == pytest.approx(math.sqrt(14 / 4))
    assert s.rmse == pytest.approx(math.sqrt(50 / 4))


def test_line_stats_empty_and_nan():
    s = stats.line_stats([])
    assert s.n == 0 and math.isnan(s.rmse)
    s = stats.line_stats([1.0, float("nan"), 3.0])
    assert s.n == 2 and s.mean == 2.0 and s.sd == 1.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-50, 50, allow_nan=False), min_size=1, max_size=200))
def test_rmse_squared_is_mean_squared_plus_sd_squared(e):
    """With 1/n in both (the paper's definitions) RMSE^2 = mean^2 + SD^2 exactly."""
    s = stats.line_stats(e)
    assert s.rmse**2 == pytest.approx(s.mean**2 + s.sd**2, rel=1e-9, abs=1e-9)
    assert s.range == pytest.approx(s.max - s.min)


def test_cross_track_sign_is_plus_to_port():
    east = stats.SurveyLine(0, (0.0, 0.0), (100.0, 0.0))
    west = stats.SurveyLine(1, (100.0, 25.0), (0.0, 25.0))
    s, e = stats.along_cross([[10.0, 2.0], [50.0, -3.0]], east)
    assert list(s) == [10.0, 50.0] and list(e) == [2.0, -3.0]  # north of a W->E line: port
    s, e = stats.along_cross([[90.0, 27.0], [10.0, 20.0]], west)
    assert list(s) == [10.0, 90.0] and list(e) == [-2.0, 5.0]  # north of an E->W line: stbd
    assert east.label == "W->E" and west.label == "E->W"
    assert stats.direction_label(math.pi / 2) == "S->N"
    assert stats.direction_label(-math.pi / 2) == "N->S"
    assert stats.direction_label(math.pi / 4) == "SW->NE"


def test_select_on_line_drops_lead_in_corridor_and_wrong_course():
    line = stats.SurveyLine(0, (0.0, 0.0), (100.0, 0.0))
    xy = np.array([[5, 0], [15, 1], [50, 20], [60, -1], [99, 0], [105, 0], [70, 0]], dtype=float)
    course = np.array([0, 0.1, 0, -0.2, 0, 0, math.pi])  # last: driving the wrong way
    m = stats.select_on_line(xy, course, line, lead_in=10.0, lead_out=0.0, corridor=10.0)
    assert list(m) == [False, True, False, True, True, False, False]
    m = stats.select_on_line(xy, None, line, lead_in=10.0, lead_out=5.0, corridor=10.0)
    assert list(m) == [False, True, False, True, False, False, True]


def test_course_over_ground_adds_the_crab_angle():
    c = stats.course_over_ground([0.0, 0.0], [1.0, 0.0], [1.0, 0.0])
    assert c[0] == pytest.approx(math.pi / 4) and c[1] == 0.0  # slow: heading kept


def test_lines_from_plan_uses_segments_and_directions():
    plan = {
        "points": [[0, 0], [50, 0], [100, 0], [110, 12], [100, 25], [50, 25], [0, 25]],
        "lines": [
            {"index": 0, "start": [0, 0], "end": [100, 0], "direction": "W->E"},
            {"index": 1, "start": [100, 25], "end": [0, 25], "direction": "E->W"},
        ],
        "segments": [
            {"kind": "line", "line": 0, "first": 0, "last": 2},
            {"kind": "turn", "line": None, "first": 2, "last": 4},
            {"kind": "line", "line": 1, "first": 4, "last": 6},
        ],
    }
    lines = stats.lines_from_plan(plan)
    assert [(ln.index, ln.start, ln.end, ln.direction) for ln in lines] == [
        (0, (0.0, 0.0), (100.0, 0.0), "W->E"),
        (1, (100.0, 25.0), (0.0, 25.0), "E->W"),
    ]
    assert lines[1].length == 100.0 and lines[1].heading == pytest.approx(math.pi)


def test_lines_from_path_finds_the_straight_runs():
    pts = [[x, 0.0] for x in range(0, 101, 5)]
    pts += [[100 + 12.5 * math.sin(a), 12.5 - 12.5 * math.cos(a)] for a in np.linspace(0.3, 2.8, 9)]
    pts += [[x, 25.0] for x in range(100, -1, -5)]
    lines = stats.lines_from_path(pts, min_length=20.0)
    assert len(lines) == 2
    assert lines[0].start == (0.0, 0.0) and lines[0].end == (100.0, 0.0)
    assert lines[1].start == (100.0, 25.0) and lines[1].end == (0.0, 25.0)
    assert lines[1].label == "E->W"


def test_interp_aligned_refuses_gaps_and_extrapolation():
    t = np.array([0.0, 1.0, 2.0, 5.0])
    y = np.array([0.0, 10.0, 20.0, 50.0])
    v, ok = stats.interp_aligned(t, y, [0.5, 1.5, 3.0, 6.0, -1.0], max_gap=1.5)
    assert list(ok) == [True, True, False, False, False]
    assert v[0] == 5.0 and v[1] == 15.0 and np.isnan(v[2])
    a, ok = stats.interp_angle([0.0, 1.0], [math.pi - 0.1, -math.pi + 0.1], [0.5], 2.0)
    assert ok[0] and abs(abs(a[0]) - math.pi) < 1e-9  # through +-pi, not through 0


def test_error_summary():
    s = stats.error_summary([3.0, -4.0])
    assert s.n == 2 and s.mean == -0.5 and s.rms == pytest.approx(math.sqrt(12.5))
    assert s.max_abs == 4.0
