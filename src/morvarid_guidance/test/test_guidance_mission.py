"""Mission parsing and every refusal reason (pure, no ROS)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from morvarid_guidance.mission import (
    Mission,
    MissionError,
    MissionLimits,
    corners_enu,
    enu_to_geodetic,
    geodetic_to_enu,
    load_mission,
    mission_from_dict,
    mission_to_dict,
    parse_mission,
)
from morvarid_guidance.planner import DEFAULT_DATUM, plan_survey
from morvarid_guidance.planner_node import resolve_mission_file

RECT = ((0.0, 0.0), (100.0, 0.0), (100.0, 40.0), (0.0, 40.0))


def enu(corners, spacing=10.0, **kw) -> Mission:
    return Mission(corners=tuple(corners), line_spacing=spacing, frame="enu", **kw)


def refused(m: Mission, limits: MissionLimits | None = None) -> str:
    with pytest.raises(MissionError) as exc:
        plan_survey(m, DEFAULT_DATUM, limits)
    return str(exc.value)


def test_caspian_field_mission_is_the_papers():
    m = load_mission(resolve_mission_file("caspian_field.yaml"))
    assert m.name == "caspian_field" and m.frame == "geodetic"
    assert m.corners[0] == (36.856451, 53.369)
    assert m.line_spacing == 25.0 and m.speed == 1.1 and m.point_spacing == 1.0
    plan = plan_survey(m)
    assert [ln.direction for ln in plan.lines] == ["W->E", "E->W", "W->E"]
    for k, ln in enumerate(plan.lines):
        assert ln.length == pytest.approx(150.0, abs=0.01)
        assert min(ln.start[1], ln.end[1]) == pytest.approx(25.0 * k, abs=0.01)
    assert np.hypot(*plan.lines[0].start) < 0.01  # starts at the paper's start point


def test_geodetic_enu_round_trip_uses_the_datum():
    e_n = geodetic_to_enu(36.856451, 53.369, DEFAULT_DATUM)
    assert np.allclose(e_n, 0.0, atol=1e-6)
    ll = enu_to_geodetic(150.0, 50.0, DEFAULT_DATUM)
    back = geodetic_to_enu(ll[0], ll[1], DEFAULT_DATUM)
    assert np.allclose(back, [150.0, 50.0], atol=1e-6)
    # one degree of latitude is about 111 km there
    assert geodetic_to_enu(37.856451, 53.369, DEFAULT_DATUM)[1] == pytest.approx(111e3, rel=0.01)


def test_yaml_json_and_dict_forms_agree():
    m = enu(RECT, 10.0, name="r", lead_in=3.0, line_azimuth=45.0)
    d = mission_to_dict(m)
    assert mission_from_dict(d) == m
    assert parse_mission(yaml.safe_dump(d)) == m
    assert parse_mission(json.dumps(d["mission"])) == m
    with_named = {
        "frame": "geodetic",
        "line_spacing": 5,
        "corners": [{"lat": 36.0, "lon": 53.0}] * 4,
    }
    assert mission_from_dict(with_named).corners[0] == (36.0, 53.0)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("[unclosed", "not valid YAML"),
        ("42", "must be a mapping"),
        ("line_spacing: 5", "missing 'corners'"),
        ("corners: [[0,0],[1,0],[1,1]]\nline_spacing: 5\nframe: enu", "exactly 4 corners"),
        ("corners: [[0,0],[1,0],[1,1],[0,1]]\nframe: enu", "missing 'line_spacing'"),
        ("corners: [[0,0],[1,0],[1,1],[0,x]]\nline_spacing: 1\nframe: enu", "corner 3"),
        ("corners: [[0,0],[1,0],[1,1],[0,1]]\nline_spacing: yes\nframe: enu", "a number"),
        ("corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: xyz", "frame must be"),
        ("corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: enu\nspeed: 9", "speed"),
        (
            "corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: enu\nturn_style: loop",
            "turn_style",
        ),
        (
            "corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: enu\nline_direction: up",
            "line_direction",
        ),
        (
            "corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: enu\nlead_in: -1",
            "lead_in",
        ),
        (
            "corners: [[0,0],[9,0],[9,9],[0,.nan]]\nline_spacing: 1\nframe: enu",
            "finite",
        ),
        (
            "corners: [[0,0],[9,0],[9,9],[0,9]]\nline_spacing: 1\nframe: enu\npoint_spacing: 0",
            "point_spacing",
        ),
    ],
)
def test_malformed_missions_are_refused_with_the_reason(text, reason):
    with pytest.raises(MissionError, match=reason):
        parse_mission(text)


def test_refused_degenerate_quadrilaterals():
    assert "degenerate" in refused(enu([(0, 0), (0, 0), (10, 10), (0, 10)]))
    assert "degenerate" in refused(enu([(0, 0), (5, 0), (10, 0), (5, 8)], 1.0))  # collinear
    assert "degenerate" in refused(enu([(0, 0), (10, 0), (10, 0.2), (0, 0.2)], 0.1))
    # a spike folding back on itself
    assert "degenerate" in refused(enu([(0, 0), (10, 0), (5, 0), (5, 5)], 1.0))


def test_refused_self_intersecting_quadrilateral():
    reason = refused(enu([(0, 0), (10, 10), (10, 0), (0, 10)], 1.0))  # a bow tie
    assert reason.startswith("self-intersecting quadrilateral")


def test_refused_non_convex_quadrilateral():
    reason = refused(enu([(0, 0), (10, 0), (3, 3), (0, 10)], 1.0))  # a dart
    assert reason.startswith("non-convex quadrilateral") and "corner 2" in reason


def test_refused_spacing():
    with pytest.raises(MissionError, match="line_spacing must be > 0"):
        plan_survey(enu(RECT, 0.0))
    with pytest.raises(MissionError, match="line_spacing must be > 0"):
        plan_survey(enu(RECT, -3.0))
    reason = refused(enu(RECT, 41.0))
    assert "wider than the area" in reason and "40.00 m" in reason
    assert len(plan_survey(enu(RECT, 40.0)).lines) == 2  # exactly as wide: both edges


def test_refused_too_many_lines():
    reason = refused(enu(RECT, 1.0), MissionLimits(max_lines=20))
    assert reason.startswith("too many lines: 41 lines")
    assert len(plan_survey(enu(RECT, 2.0), limits=MissionLimits(max_lines=21)).lines) == 21
    assert "too many path points" in refused(
        enu(RECT, 10.0, point_spacing=0.5), MissionLimits(max_points=500)
    )


def test_refused_coordinates_out_of_range():
    for bad, what in (((95.0, 53.0), "latitude 95"), ((36.0, 190.0), "longitude 190")):
        corners = [(36.0, 53.0), (36.0, 53.001), (36.001, 53.001), bad]
        m = Mission(corners=tuple(corners), line_spacing=10.0)
        with pytest.raises(MissionError, match="coordinates out of range") as exc:
            plan_survey(m)
        assert what in str(exc.value)
    far = Mission(
        corners=((37.5, 53.369), (37.5, 53.37), (37.501, 53.37), (37.501, 53.369)),
        line_spacing=10.0,
    )
    reason = refused(far)
    assert reason.startswith("coordinates out of range: corner") and "from the datum" in reason


def test_geodetic_corners_convert_about_the_datum():
    m = load_mission(resolve_mission_file("caspian_field.yaml"))
    c = corners_enu(m, DEFAULT_DATUM)
    assert np.allclose(c, [[0, 0], [150, 0], [150, 50], [0, 50]], atol=1e-3)
    shifted = corners_enu(m, (36.856451, 53.368, 0.0))
    assert shifted[0, 0] == pytest.approx(0.001 * 111320 * math.cos(math.radians(36.856)), 0.01)
