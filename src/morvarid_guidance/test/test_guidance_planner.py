"""Survey planner geometry: rotated, skewed and tiny areas, turns, start, plan JSON, GeoJSON."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_guidance.mission import Mission, MissionLimits, load_mission
from morvarid_guidance.planner import (
    SCHEMA,
    Plan,
    PlanError,
    compass_direction,
    plan_survey,
    plan_to_geojson,
    turn_arcs,
)
from morvarid_guidance.planner_node import resolve_mission_file


def enu(corners, spacing, **kw) -> Mission:
    return Mission(corners=tuple(corners), line_spacing=spacing, frame="enu", **kw)


def rotated_rect(w, h, angle_deg, origin=(20.0, -30.0)):
    a = math.radians(angle_deg)
    d = np.array([math.cos(a), math.sin(a)])
    n = np.array([-d[1], d[0]])
    o = np.array(origin)
    return [tuple(o), tuple(o + w * d), tuple(o + w * d + h * n), tuple(o + h * n)]


def inside(poly, p, tol=1e-6) -> bool:
    poly = np.asarray(poly, float)
    s = []
    for i in range(4):
        a, b = poly[i], poly[(i + 1) % 4]
        s.append((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
    return all(x >= -tol for x in s) or all(x <= tol for x in s)


def check_structure(plan: Plan):
    pts = plan.points
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assert steps.max() <= plan.point_spacing + 1e-6 and steps.min() > 0
    assert plan.segments[0].first == 0 and plan.segments[-1].last == len(pts) - 1
    for a, b in zip(plan.segments[:-1], plan.segments[1:], strict=True):
        assert a.last == b.first  # contiguous, sharing the end point
    # the heading along the path never jumps (arcs are tangent to the lines): at most
    # the angle one point spacing subtends on the turn radius
    ang = np.arctan2(*np.diff(pts, axis=0).T[::-1])
    jump = np.abs(np.remainder(np.diff(ang) + np.pi, 2 * np.pi) - np.pi)
    assert jump.max() <= plan.point_spacing / plan.turn_radius + 1e-6
    for seg in plan.segments:
        if seg.kind == "line":
            ln = plan.lines[seg.line]
            assert np.allclose(pts[seg.first], ln.start) and np.allclose(pts[seg.last], ln.end)


def test_field_plan_structure_and_paper_turns():
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    check_structure(plan)
    kinds = [s.kind for s in plan.segments]
    assert kinds == ["lead_in", "line", "lead_out", "turn"] * 2 + ["lead_in", "line", "lead_out"]
    assert plan.turn_radius == pytest.approx(12.5)  # the paper's arc: spacing / 2
    turn = plan.segments[3]
    arc = plan.points[turn.first : turn.last + 1]
    centre = 0.5 * (arc[0] + arc[-1])
    assert np.allclose(np.hypot(*(arc - centre).T), 12.5, atol=1e-6)
    assert arc[:, 0].min() >= 150.0 - 1e-6  # the turn is outside the surveyed lines
    assert np.hypot(*(plan.points[plan.segments[0].first] - (-10.0, 0.0))) < 0.01  # lead-in


def test_rotated_area_lines_follow_the_longest_edge():
    corners = rotated_rect(120.0, 45.0, 33.0)
    plan = plan_survey(enu(corners, 10.0))
    check_structure(plan)
    assert len(plan.lines) == 5  # offsets 0, 10, ..., 40 across 45 m
    for k, ln in enumerate(plan.lines):
        assert ln.length == pytest.approx(120.0, abs=1e-6)
        assert abs(math.remainder(ln.heading - math.radians(33.0), math.pi)) < 1e-9
        assert inside(corners, ln.start) and inside(corners, ln.end)
        if k:
            prev = plan.lines[k - 1]
            n = np.array([-math.sin(prev.heading), math.cos(prev.heading)])
            assert abs(float((ln.start - prev.start) @ n)) == pytest.approx(10.0)
            assert math.cos(ln.heading - prev.heading) == pytest.approx(-1.0)


def test_azimuth_option_sets_the_line_direction():
    square = [(0, 0), (60, 0), (60, 60), (0, 60)]
    plan = plan_survey(enu(square, 15.0, line_azimuth=0.0))  # lines to the North
    assert len(plan.lines) == 5
    assert [ln.direction for ln in plan.lines[:2]] == ["S->N", "N->S"]
    assert all(ln.length == pytest.approx(60.0) for ln in plan.lines)


def test_skewed_area_chords_and_square_turns():
    corners = [(0.0, 0.0), (100.0, 0.0), (130.0, 40.0), (-20.0, 40.0)]  # a trapezoid
    m = enu(corners, 8.0, lead_in=5.0, lead_out=3.0)
    plan = plan_survey(m)
    check_structure(plan)
    assert len(plan.lines) == 6
    for ln in plan.lines:
        assert inside(corners, ln.start) and inside(corners, ln.end)
        y = ln.start[1]
        assert ln.length == pytest.approx(100.0 + 1.25 * y, abs=1e-6)  # the chord at y
    for k in range(len(plan.lines) - 1):
        segs = [s for s in plan.segments if s.kind == "turn"]
        turn = segs[k]
        a, b = plan.points[turn.first], plan.points[turn.last]
        assert a[0] == pytest.approx(b[0], abs=1e-6)  # starts and ends level
        assert abs(b[1] - a[1]) == pytest.approx(8.0)
    for seg in plan.segments:
        length = float(np.hypot(*(plan.points[seg.last] - plan.points[seg.first])))
        if seg.kind == "lead_in":
            assert length >= 5.0 - 1e-6
        if seg.kind == "lead_out":
            assert length >= 3.0 - 1e-6


def test_tiny_area_gets_bulb_turns():
    m = enu([(0, 0), (6, 0), (6, 3), (0, 3)], 1.0, lead_in=1.0, lead_out=1.0)
    plan = plan_survey(m, limits=MissionLimits(turning_diameter=8.0))
    check_structure(plan)
    assert len(plan.lines) == 4 and plan.turn_radius == pytest.approx(4.0)
    turn = next(s for s in plan.segments if s.kind == "turn")
    arc = plan.points[turn.first : turn.last + 1]
    # the bulb swings out to both sides of the two lines, further than the spacing
    assert arc[:, 1].min() < -2.0 and arc[:, 1].max() > 3.0
    # the same area with the paper's arc (forced) stays between the lines
    arc_plan = plan_survey(
        enu([(0, 0), (6, 0), (6, 3), (0, 3)], 1.0, turn_style="arc"),
        limits=MissionLimits(turning_diameter=8.0),
    )
    assert arc_plan.turn_radius == pytest.approx(0.5)
    t2 = next(s for s in arc_plan.segments if s.kind == "turn")
    a2 = arc_plan.points[t2.first : t2.last + 1]
    assert a2[:, 1].min() >= -1e-9 and a2[:, 1].max() <= 1.0 + 1e-9


def test_turn_arcs_reduce_to_the_semicircle():
    (arc,) = turn_arcs(10.0, 5.0)
    assert arc[0] == (0.0, 5.0) and arc[2] == pytest.approx(math.pi)
    bulb = turn_arcs(4.0, 5.0)
    assert len(bulb) == 3
    assert bulb[0][2] < 0 and bulb[1][2] > math.pi and bulb[2][2] < 0  # out, round, in
    total = sum(sw for _, _, sw in bulb)
    assert total == pytest.approx(math.pi)  # a 180 deg change of heading in all


def test_start_at_the_end_nearest_the_boat():
    rect = [(0, 0), (100, 0), (100, 40), (0, 40)]
    for boat, first in (((-5, -5), (-10, 0)), ((105, 45), (110, 40)), ((110, -2), (110, 0))):
        plan = plan_survey(enu(rect, 10.0), boat=boat)
        assert np.allclose(plan.points[0], first, atol=1e-6), (boat, plan.points[0])
    assert np.allclose(plan_survey(enu(rect, 10.0)).points[0], (-10, 0))


def test_plan_json_round_trip_and_schema():
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    d = plan.to_dict()
    assert d["schema"] == SCHEMA and d["datum"] == {"lat": 36.856451, "lon": 53.369, "alt": 0.0}
    assert d["lines"][0]["direction"] == "W->E" and d["segments"][1]["kind"] == "line"
    back = Plan.from_json(plan.to_json())
    assert np.allclose(back.points, plan.points, atol=1e-4)
    assert [s.to_dict() for s in back.segments] == [s.to_dict() for s in plan.segments]
    assert back.speed == 1.1 and back.line_spacing == 25.0


@pytest.mark.parametrize(
    ("mutate", "reason"),
    [
        (lambda d: d.update(schema="other/1"), "schema"),
        (lambda d: d.update(points=[[0, 0]]), "at least 2"),
        (lambda d: d["segments"][1].update(first=3), "contiguous"),
        (lambda d: d["segments"][-1].update(last=10**6), "outside"),
        (lambda d: d["segments"][0].update(kind="loop"), "unknown segment kind"),
        (lambda d: d.pop("lines"), "malformed"),
        (lambda d: d.update(speed=0), "speed"),
    ],
)
def test_bad_plan_json_is_refused(mutate, reason):
    d = plan_survey(enu([(0, 0), (50, 0), (50, 20), (0, 20)], 10.0)).to_dict()
    mutate(d)
    with pytest.raises(PlanError, match=reason):
        Plan.from_dict(d)
    with pytest.raises(PlanError, match="not JSON"):
        Plan.from_json("{nope")


def test_geojson_export():
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    gj = plan_to_geojson(plan)
    assert gj["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in gj["features"]]
    assert kinds[:2] == ["area", "path"] and kinds.count("line") == 3
    area = gj["features"][0]["geometry"]["coordinates"][0]
    assert area[0] == pytest.approx([53.369, 36.856451], abs=1e-8)  # [lon, lat]
    line0 = next(f for f in gj["features"] if f["properties"]["kind"] == "line")
    assert line0["properties"]["direction"] == "W->E"
    assert line0["geometry"]["coordinates"][0] == pytest.approx([53.369, 36.856451], abs=1e-8)


def test_compass_direction_names():
    assert compass_direction(0.0) == "W->E"
    assert compass_direction(math.pi) == "E->W"
    assert compass_direction(math.pi / 2) == "S->N"
    assert compass_direction(math.radians(45)) == "SW->NE"


# ---------------------------------------------------------------------- start near the boat
AREA_NS = {  # a 400 m x 475 m area of one's own: lines North-South along the long edges
    "frame": "enu",
    "corners": [[0, 0], [400, 0], [400, 475], [0, 475]],
    "line_spacing": 25.0,
}


def test_an_area_of_ones_own_starts_at_the_line_nearest_the_boat_and_says_so():
    from morvarid_guidance.mission import mission_from_dict
    from morvarid_guidance.planner import Plan, plan_survey

    m = mission_from_dict(AREA_NS)
    default = plan_survey(m)  # no position: the longest edge's first corner (East 400)
    assert default.lines[0].start[0] == pytest.approx(400.0)
    assert default.extra["start"]["boat"] is None
    assert "no boat position" in default.extra["start"]["text"]
    for boat, east, north_end in (
        ((-20.0, -12.0), 0.0, "S"),  # beside the south-west corner
        ((420.0, 490.0), 400.0, "N"),  # beside the north-east corner
        ((-5.0, 480.0), 0.0, "N"),
        ((410.0, -30.0), 400.0, "S"),
    ):
        plan = plan_survey(m, boat=boat)
        first = plan.lines[0]
        assert first.start[0] == pytest.approx(east), boat
        assert first.direction == ("S->N" if north_end == "S" else "N->S")
        st = plan.extra["start"]
        # the first path point is the lead-in start, the nearest of the four candidates
        d = float(np.hypot(*(plan.points[0] - np.asarray(boat))))
        assert st["distance_m"] == pytest.approx(d, abs=1e-3)
        assert d < 40.0
        assert st["end"].startswith(north_end) and "nearest the boat" in st["text"]
        # the plan JSON carries it (morvarid.plan/1 "start"), and it round-trips
        back = Plan.from_json(plan.to_json())
        assert back.extra["start"] == st


def test_boustrophedon_is_the_paper_pattern_with_semicircle_turns():
    """The one rectangular survey-path generator (synthetic bags, EKF runs)."""
    from morvarid_guidance.planner import boustrophedon

    plan = boustrophedon(3, 150.0, 25.0, point_spacing=1.0, lead_in=10.0, origin=(5.0, 2.0))
    assert [ln.direction for ln in plan.lines] == ["W->E", "E->W", "W->E"]
    assert [s.kind for s in plan.segments] == ["lead_in", "line", "turn", "line", "turn", "line"]
    assert plan.points[0].tolist() == [-5.0, 2.0] and plan.points[-1].tolist() == [155.0, 52.0]
    steps = np.hypot(*np.diff(plan.points, axis=0).T)
    assert steps.max() <= 1.0 + 1e-9 and steps.min() > 0.9
    turn = plan.segments[2]
    pts = plan.points[turn.first : turn.last + 1]
    centre = np.array([155.0, 14.5])  # line 0 ends at (155, 2); radius spacing / 2
    assert np.allclose(np.hypot(*(pts - centre).T), 12.5)
    assert Plan.from_dict(plan.to_dict()).lines[1].start.tolist() == [155.0, 27.0]
