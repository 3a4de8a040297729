"""Obstacle avoidance (avoidance.py), the gaps it leaves and the plan that re-runs them;
closed loops on the simulated hull with world obstacles (SIMULATED, truth-fed tracks)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from morvarid_common.obstacles import Circle, Track
from morvarid_guidance.avoidance import Avoidance, AvoidanceConfig, GapRecorder, classify
from morvarid_guidance.closed_loop import Noise, run_closed_loop, truth_tracks
from morvarid_guidance.mission import load_mission
from morvarid_guidance.planner import PlanError, gap_plan, plan_survey

DATA = Path(__file__).resolve().parents[3] / "bench" / "data"
CFG = AvoidanceConfig()


def cpa(x, y, h, speed, tr: Track, horizon: float) -> float:
    px, py = tr.x - x, tr.y - y
    wx, wy = tr.vx - speed * math.cos(h), tr.vy - speed * math.sin(h)
    tau = min(max(-(px * wx + py * wy) / max(wx * wx + wy * wy, 1e-9), 0.0), horizon)
    return math.hypot(px + wx * tau, py + wy * tau) - tr.radius


def test_no_tracks_leave_the_heading_alone():
    a = Avoidance()
    d = a.step(0.0, 0.0, 0.0, 0.0, 1.1, 0.3, [])
    assert d.heading == 0.3 and not d.active and d.speed_scale == 1.0 and a.manoeuvres == 0
    far = [Track(200.0, 0.0, 1.0, id=1)]  # far ahead
    d = a.step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, far)
    assert d.heading == 0.0 and not d.active


def test_a_buoy_dead_ahead_is_passed_to_starboard_clear_of_the_safety_radius():
    a = Avoidance()
    buoy = Track(15.0, 0.0, 0.5, id=7)
    d = a.step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, [buoy])
    assert d.active and d.heading < -math.radians(5) and d.encounter == "static"
    assert a.sides[7] == 1.0  # left to port: we go to its starboard side
    assert cpa(0.0, 0.0, d.heading, 1.1, buoy, CFG.horizon) >= CFG.safety_radius + CFG.safety_margin
    # a boat already left of it keeps passing it on that side
    b = Avoidance()
    d = b.step(0.0, 0.0, 2.0, 0.0, 1.1, 0.0, [buoy])
    assert d.heading > 0.0 and b.sides[7] == -1.0


def test_colregs_encounters_and_the_side_they_ask_for():
    # head-on (rule 14): both turn to starboard
    head_on = Track(40.0, 0.5, 2.0, vx=-1.0, age=5.0, id=1)
    assert classify(0.0, 1.1, head_on, 0.0, 0.0, CFG) == "head_on"
    # crossing with it on our starboard (rule 15): give way
    give = Track(20.0, -20.0, 2.0, vy=1.0, age=5.0, id=2)
    assert classify(0.0, 1.1, give, 0.0, 0.0, CFG) == "crossing_give_way"
    stand = Track(20.0, 20.0, 2.0, vy=-1.0, age=5.0, id=3)
    assert classify(0.0, 1.1, stand, 0.0, 0.0, CFG) == "crossing_stand_on"
    # overtaking (rule 13): a slower vessel ahead on the same course
    slow = Track(15.0, 0.0, 2.0, vx=0.4, age=5.0, id=4)
    assert classify(0.0, 1.1, slow, 0.0, 0.0, CFG) == "overtaking"
    assert classify(0.0, 1.1, Track(5.0, 5.0, 1.0, id=5), 0.0, 0.0, CFG) == "static"
    # a young track's velocity is noise: static until vessel_min_age
    young = Track(20.0, 20.0, 2.0, vy=-1.0, age=0.5, id=6)
    assert classify(0.0, 1.1, young, 0.0, 0.0, CFG) == "static"
    for tr in (head_on, give):
        d = Avoidance().step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, [tr])
        assert d.active and d.heading < 0.0, tr  # a turn to starboard
        # it is left to port at the closest approach of the chosen heading
        h, sp = d.heading, 1.1
        px, py = tr.x, tr.y
        wx, wy = tr.vx - sp * math.cos(h), tr.vy - sp * math.sin(h)
        tau = max(-(px * wx + py * wy) / (wx * wx + wy * wy), 0.0)
        qx, qy = px + wx * tau, py + wy * tau
        assert math.cos(h) * qy - math.sin(h) * qx > 0.0


def test_nothing_admissible_brakes_and_turns_away():
    a = Avoidance()
    ring = [Track(3.0 * math.cos(k), 3.0 * math.sin(k), 0.5, id=k) for k in range(7)]
    d = a.step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, ring)
    assert d.speed_scale == 0.0 and d.active


def test_gap_recorder_opens_merges_and_closes_per_line():
    g = GapRecorder(tolerance=1.5, merge=3.0)
    for s in range(0, 20):
        g.update(False, 0, float(s), 80.0, 0.2)  # on the line, no manoeuvre: nothing
    assert g.report() == []
    g.update(True, 0, 20.0, 80.0, 0.5)  # a manoeuvre starts, still on the line
    for s, e in ((21, 1.6), (22, 3.0), (28, 5.0), (34, 1.4), (35, 1.6), (40, 0.5), (41, 0.2)):
        g.update(s < 30, 0, float(s), 80.0, e)
    assert g.report() == [{"line": 1, "start_m": 21.0, "end_m": 40.0}]
    # open at the end of a line: closed at its length when the line changes
    g.update(True, 1, 70.0, 75.0, 4.0)
    g.update(True, -1, 0.0, 0.0, 6.0)
    assert g.report()[-1] == {"line": 2, "start_m": 70.0, "end_m": 75.0}


def test_gap_plan_re_runs_the_stretches_in_their_direction():
    plan = plan_survey(load_mission(DATA / "obstacle_survey.yaml"))
    gaps = [
        {"line": 1, "start_m": 30.0, "end_m": 52.0},
        {"line": 2, "start_m": 10.0, "end_m": None},
    ]
    p = gap_plan(plan, gaps)
    assert len(p.lines) == 2
    assert np.allclose(p.lines[0].start, [30.0, 0.0]) and np.allclose(p.lines[0].end, [52.0, 0.0])
    assert p.lines[0].heading == plan.lines[0].heading
    assert np.allclose(p.lines[1].start, [70.0, 20.0]) and np.allclose(p.lines[1].end, [0.0, 20.0])
    assert [s.kind for s in p.segments][:3] == ["lead_in", "line", "lead_out"]
    assert np.allclose(p.points[0], [20.0, 0.0])  # the lead-in
    type(p).from_json(p.to_json())  # a valid plan
    with pytest.raises(PlanError):
        gap_plan(plan, [{"line": 9, "start_m": 0.0, "end_m": 1.0}])
    with pytest.raises(PlanError):
        gap_plan(plan, [])


def test_truth_tracks_range_and_polygons():
    from morvarid_common.obstacles import Polygon

    obs = [Circle(10.0, 0.0, 1.0), Circle(100.0, 0.0, 1.0), Polygon(((0, 5), (4, 5), (4, 8)))]
    tr = truth_tracks(obs, 0.0, 0.0, 0.0, sense_range=30.0)
    assert [t.id for t in tr][0] == 0 and all(t.id != 1 for t in tr)
    poly = [t for t in tr if t.id >= 2000]
    assert len(poly) >= 5 and all(t.radius == 1.0 for t in poly)


@pytest.mark.parametrize("algorithm", ["search_ball", "los", "ilos", "alos"])
def test_closed_loop_passes_the_buoy_and_the_moored_boat_and_rejoins(algorithm):
    plan = plan_survey(load_mission(DATA / "obstacle_survey.yaml"))
    r = run_closed_loop(
        plan,
        algorithm,
        obstacles=DATA / "obstacle_buoy_moored.yaml",
        noise=Noise(0.3, 0.01, 0.02, 0.002),
        seed=3,
    )
    assert r.done_time is not None
    assert r.obstacle_distance.min() >= CFG.safety_radius
    gaps = r.gaps
    assert gaps and all(g["line"] == 1 for g in gaps)
    # the buoy at 40 m along line 1 (radius 0.5): a gap covers it
    assert any(g["start_m"] < 40.0 - 0.5 and g["end_m"] > 40.5 for g in gaps)
    assert r.guidance.last.progress["gaps"] == gaps
    # the true track back within the gap tolerance within 10 m past the buoy's far edge
    on = (r.line == 0) & (r.segment_code == 2)
    xs, ys = r.xy[on, 0], r.xy[on, 1]
    back = xs[(xs > 40.5) & (np.abs(ys) <= CFG.gap_tolerance)]
    assert back.size and back[0] - 40.5 <= 10.0


def test_inside_the_safety_distance_only_headings_that_open_it():
    buoy = Track(2.0, 0.5, 0.5, id=3)  # 1.6 m off our bow: inside safety + margin
    d = Avoidance().step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, [buoy])
    assert d.active
    # moving on d.heading the distance grows: (boat velocity) . (boat - buoy) > 0
    assert math.cos(d.heading) * (0.0 - 2.0) + math.sin(d.heading) * (0.0 - 0.5) > 0.0


def test_a_buoy_first_seen_with_a_noisy_velocity_is_still_avoided():
    # a new lidar track's velocity is noise (0.5 m/s here): taken for a vessel standing
    # on, it was left alone until 6 m (0.2 m/s tracks later); now it is static
    a = Avoidance()
    young = Track(15.0, 0.0, 0.5, vx=0.0, vy=-0.5, age=0.3, id=2)
    d = a.step(0.0, 0.0, 0.0, 0.0, 1.1, 0.0, [young])
    assert a.encounters.get(2) is None and d.active
    later = Track(15.0, 0.0, 0.5, vx=0.05, vy=0.02, age=3.0, id=2)
    d = a.step(3.0, 3.0, 0.0, 0.0, 1.1, 0.0, [later])
    assert d.active and a.sides[2] == 1.0


def test_the_window_keeps_the_side_under_a_noisy_pose():
    # the buoy dead ahead, the pose jittering 0.3 m across: every decision passes it on
    # the one side remembered (the nearest admissible heading alone flipped sides)
    rng = np.random.default_rng(4)
    a = Avoidance()
    buoy = Track(20.0, 0.0, 0.5, id=9)
    signs = set()
    for k in range(60):
        x = 0.15 * k
        y = rng.normal(0.0, 0.3)
        d = a.step(0.1 * k, x, y, 0.0, 1.1, rng.normal(0.0, 0.05), [buoy])
        if d.active:
            c, s = math.cos(d.heading), math.sin(d.heading)
            px, py = buoy.x - x, buoy.y - y
            wx, wy = -1.1 * c, -1.1 * s
            tau = max(-(px * wx + py * wy) / (wx * wx + wy * wy), 0.0)
            signs.add(c * (py + wy * tau) - s * (px + wx * tau) > 0.0)
    assert signs == {a.sides[9] > 0}


def test_once_passed_the_remembered_side_no_longer_holds_the_boat_off_the_line():
    # passed north of a buoy now 10 m behind (side -1: it was left to starboard); back
    # along the line it would lie to port, which must not count: that held the boat on
    # a heading away from the line and it overshot by 3.6 m
    a = Avoidance()
    a.sides[5] = -1.0
    buoy = Track(40.0, 0.0, 0.5, id=5)
    d = a.step(0.0, 50.0, -1.0, 0.0, 1.1, 0.0, [buoy])
    assert d.heading == 0.0 and not d.active


@pytest.mark.parametrize("north", [0.2, -0.2])
def test_a_cross_current_is_in_the_window(north):
    # 0.2 m/s across the line: without the current in the boat's velocity the window
    # let it drift to 3.6 m of the buoy and swerve 7-8 m off the line (rejoin 10.3 m)
    from morvarid_model.environment import EnvironmentParams

    plan = plan_survey(load_mission(DATA / "obstacle_survey.yaml"))
    r = run_closed_loop(
        plan,
        "alos",
        obstacles=[Circle(40.0, 0.3, 0.5, name="buoy")],
        noise=Noise(0.3, 0.01, 0.02, 0.002),
        seed=3,
        env=EnvironmentParams(current_north=north, seed=3),
    )
    assert r.done_time is not None
    assert r.obstacle_distance[0] >= CFG.safety_radius + 1.0
    on = (r.line == 0) & (r.segment_code == 2)
    xs, ys = r.xy[on, 0], r.xy[on, 1]
    assert np.abs(ys).max() < 6.5
    back = xs[(xs > 40.5) & (np.abs(ys) <= CFG.gap_tolerance)]
    assert back.size and back[0] - 40.5 <= 10.0
