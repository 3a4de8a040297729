"""Time left (pure): planned time with the turns, paced, never rising while progressing."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_guidance.guidance import Guidance
from morvarid_guidance.mission import mission_from_dict
from morvarid_guidance.planner import plan_survey
from morvarid_guidance.time_left import TimeLeft, planned_left, time_table


def test_time_table_integrates_the_speed_profile():
    s = np.array([0.0, 10.0, 20.0, 30.0])
    u = np.array([1.0, 1.0, 0.5, 0.5])
    t = time_table(s, u)
    assert t[-1] == 0.0
    assert t[2] == pytest.approx(20.0)
    assert t[1] == pytest.approx(20.0 + 10.0 / 0.75)
    assert t[0] == pytest.approx(t[1] + 10.0)
    assert planned_left(t, 1, 0.5) == pytest.approx(0.5 * (t[1] + t[2]))
    assert planned_left(t, 99, 2.0) == 0.0  # clamped to the end


def test_on_pace_the_estimate_counts_down_with_time():
    eta = TimeLeft()
    planned = 1000.0
    for k in range(600):
        est = eta.update(float(k), planned - k)
    assert est == pytest.approx(planned - 599, rel=1e-6)


def test_a_slower_boat_gets_a_longer_estimate_that_never_rises():
    eta = TimeLeft(tau=20.0)
    prev = None
    for k in range(5000):  # half the planned pace: 1 s of plan every 2 s
        est = eta.update(float(k), 3000.0 - 0.5 * k)
        if prev is not None:
            assert est <= prev + 1e-9  # progress every step: never up
        prev = est
        if k == 1000:  # the truth (4000 s) is above: it holds rather than count down
            assert est >= 2900.0
    # the pace is learnt (about 2 s per planned s) and, once the truth has come below
    # the held value, the estimate follows it
    assert eta.pace == pytest.approx(2.0, rel=0.05)
    assert est == pytest.approx(2.0 * (3000.0 - 0.5 * 4999), rel=0.1)


def test_updates_faster_than_the_progress_never_raise_it():
    """10 Hz updates, the planned time left falling only every 5th one (the foot point
    moves in steps), a boat slower than planned while the pace is learnt: never up."""
    eta = TimeLeft(tau=5.0, window=60.0, min_planned=5.0)
    prev = None
    for k in range(3000):
        t = 0.1 * k
        est = eta.update(t, 600.0 - 0.35 * (t // 0.5) * 0.5)
        if prev is not None:
            assert est <= prev + 1e-9, (t, est, prev)
        prev = est
    assert eta.pace > 1.5  # the slowness is learnt, shown as a held estimate


def test_without_progress_it_may_rise_and_ends_at_zero():
    eta = TimeLeft(tau=5.0, window=60.0, min_planned=5.0)
    for k in range(100):
        eta.update(float(k), 500.0 - k)
    held = eta.estimate
    for k in range(100, 200):  # held in place (paused): planned stays, time passes
        eta.update(float(k), 400.0)
    assert eta.estimate > held  # the pace learns the stop
    assert eta.update(300.0, 0.0) == 0.0


def survey_plan():
    m = mission_from_dict(
        {
            "frame": "enu",
            "corners": [[0, 0], [100, 0], [100, 60], [0, 60]],
            "line_spacing": 20.0,
        }
    )
    return plan_survey(m, boat=(-10.0, 0.0))


def test_guidance_time_left_is_smooth_through_turns():
    """Along the path at the planned speed: no jump in a turn, unlike remaining/speed."""
    plan = survey_plan()
    g = Guidance()
    g.set_plan(plan, [plan.points[0][0], plan.points[0][1], 0.0, 1.0, 0.0, 0.0])
    track, prof = g.track, g._profile
    t = 0.0
    lefts, naive = [], []
    for i in range(0, len(track.points) - 3, 2):
        p = track.points[i]
        ang = float(track.angle[min(i, len(track.angle) - 1)])
        u = float(prof[i])
        out = g.update(t, [p[0], p[1], ang, u, 0.0, 0.0])
        lefts.append(out.progress["time_left_s"])
        naive.append(out.progress["remaining_m"] / max(out.progress["speed"], 0.5))
        t += float(track.s[i + 2] - track.s[i]) / max(u, 0.05)
    d = np.diff(lefts)
    assert np.all(d <= 1e-6)  # never up while progressing
    # the naive estimate jumps at every turn by much more than the step's time
    assert np.max(np.abs(np.diff(naive))) > 5.0 * np.max(np.abs(d))
