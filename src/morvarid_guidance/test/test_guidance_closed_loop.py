"""Closed loop on the paper's Caspian field mission (simulated hull, no ROS).

Planner + guidance + mixer + ``morvarid_model.hull_sim.HullSimulator`` (thruster lag and
limits of the paper's 150 N simulation), the truth state fed to the guidance. Per-line
statistics on the straight lines (turns, lead-ins/outs and the first 10 m of every line
left out), as Table 3.

The Table 3 sign question (see ``line_stats``): a current across the lines is a world-
fixed cause, so in the fixed (north-positive) frame its offset has one sign on every
line and in the port (+ left of the direction) frame the sign flips between W->E and
E->W lines; a thruster misalignment is body-fixed and does the opposite. The tests
assert both, with the numbers the simulation gives.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_guidance.closed_loop import STATE_CODES, Noise, run_closed_loop
from morvarid_guidance.guidance import GuidanceConfig
from morvarid_guidance.line_stats import line_statistics, turn_overshoot
from morvarid_guidance.mission import load_mission
from morvarid_guidance.planner import plan_survey
from morvarid_guidance.planner_node import resolve_mission_file
from morvarid_model.environment import EnvironmentParams
from morvarid_model.thrusters import ThrusterParams

ALGS = ("search_ball", "los", "ilos", "alos")
PLAN = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
MIS = ThrusterParams(misalignment=math.radians(2.0))
SOUTH = EnvironmentParams(current_north=-0.2)  # across the lines, toward the shore
NORTH = EnvironmentParams(current_north=0.2)


def stats(run, frame="port"):
    lines = np.where(run.segment_code == 2, run.line, -1)
    return line_statistics(run.xy, PLAN, lines, skip_start=10.0, frame=frame)


@pytest.fixture(scope="module")
def calm():
    return {a: run_closed_loop(PLAN, a) for a in ALGS}


@pytest.fixture(scope="module")
def disturbed():
    return {a: run_closed_loop(PLAN, a, env=SOUTH, thrusters=MIS) for a in ALGS}


@pytest.fixture(scope="module")
def disturbed_north():
    return {
        a: run_closed_loop(PLAN, a, env=NORTH, thrusters=MIS)
        for a in ("search_ball", "ilos", "alos")
    }


def test_calm_water_every_algorithm_holds_the_lines(calm):
    for alg, run in calm.items():
        st = stats(run)
        assert len(st) == 3
        for s in st:
            assert s.n > 1000, (alg, s)
            assert s.sd <= 0.3, (alg, s)
            assert abs(s.mean) <= 0.2, (alg, s)


def test_paper_algorithm_offset_depends_on_the_line_direction(disturbed, disturbed_north):
    # current (0.2 m/s toward the South) + 2 deg misalignment: the search ball sits about
    # 2 m downstream. + to port of each line: negative on W->E lines, positive on the
    # E->W line, as Table 3's signs; in the fixed north-positive frame one sign (South).
    port = stats(disturbed["search_ball"])
    assert [s.direction for s in port] == ["W->E", "E->W", "W->E"]
    assert port[0].mean < -1.0 and port[1].mean > 1.0 and port[2].mean < -1.0
    fixed = stats(disturbed["search_ball"], frame="fixed")
    assert all(s.mean < -1.0 for s in fixed)
    # the current toward the North puts it on the other side of every line
    north = stats(disturbed_north["search_ball"], frame="fixed")
    assert all(s.mean > 1.0 for s in north)
    for s in port:
        assert s.sd < 0.3  # a steady offset, not an oscillation (Table 3: SD << RMSE)


def test_misalignment_alone_flips_the_sign_in_the_fixed_frame():
    # body-fixed: the boat sits to starboard of every line, so North-positive offsets
    # are negative on W->E lines and positive on the E->W line (Table 3's fixed-frame
    # pattern); with the paper's law the size is only centimetres.
    run = run_closed_loop(PLAN, "search_ball", thrusters=MIS)
    fixed = stats(run, frame="fixed")
    assert fixed[0].mean < 0 < fixed[1].mean and fixed[2].mean < 0
    port = stats(run)
    assert all(s.mean < 0 for s in port)
    assert all(abs(s.mean) < 0.1 for s in port)


def test_ilos_and_alos_remove_the_offset(disturbed, disturbed_north):
    for runs in (disturbed, disturbed_north):
        paper = stats(runs["search_ball"])
        for alg in ("ilos", "alos"):
            for s, p in zip(stats(runs[alg]), paper, strict=True):
                assert s.rmse <= 0.3, (alg, s)
                assert s.rmse <= p.rmse / 3.0, (alg, s, p)
    # plain LOS keeps the offset that the current makes, Delta tan(crab) (the loop gives
    # the guidance the true current, so no heading error of the feed-forwards adds to it)
    crab = math.asin(0.2 / PLAN.speed)
    offset = GuidanceConfig().lookahead * math.tan(crab)
    los = stats(disturbed["los"])
    assert all(0.7 * offset < abs(s.mean) < 1.3 * offset for s in los), (offset, los)


def test_alos_with_measurement_noise():
    noise = Noise(position=0.1, heading=math.radians(0.5), velocity=0.02, yaw_rate=0.002)
    run = run_closed_loop(PLAN, "alos", env=SOUTH, thrusters=MIS, noise=noise, seed=3)
    assert all(s.rmse <= 0.3 for s in stats(run))


def test_turns_overshoot_the_next_line_by_at_most_5_m(calm, disturbed, disturbed_north):
    for runs in (calm, disturbed, disturbed_north):
        for alg, run in runs.items():
            ov = turn_overshoot(run.xy, PLAN)
            assert len(ov) == 2 and all(0.0 <= x <= 5.0 for x in ov), (alg, ov)


def test_mission_ends_stopped_near_its_last_point(calm, disturbed):
    last = PLAN.points[-1]
    for runs in (calm, disturbed):
        for alg, run in runs.items():
            assert run.done_time is not None, alg
            x, y, psi, u, v, r = run.final_state
            assert math.hypot(x - last[0], y - last[1]) <= 3.0, alg
            assert math.hypot(u, v) < 0.1, alg
            # held without oscillation: over the last 5 s (complete_hold_s) the boat
            # stays put and the heading steady
            tail = run.t >= run.t[-1] - 5.0
            xy = run.xy[tail]
            assert np.ptp(xy[:, 0]) < 0.3 and np.ptp(xy[:, 1]) < 0.3, alg
            assert np.ptp(run.states[tail, 2]) < math.radians(3), alg
            assert np.all(run.state_code[tail] == STATE_CODES["complete"])


def test_literal_eq14_without_yaw_rate_damping_limit_cycles():
    # why guidance.GuidanceConfig.sb_kr defaults to 2: eq 14 as printed (no yaw-rate
    # term) limit-cycles on this hull model, whose Munk moment makes it directionally
    # unstable at 1.1 m/s (with the paper's misprinted +(m11/m22) u r it would be stable)
    cfg = replace(GuidanceConfig(), sb_kr=0.0)
    run = run_closed_loop(PLAN, "search_ball", guidance_config=cfg)
    sat = np.mean((run.thrust_cmd >= 149.9) | (run.thrust_cmd <= -74.9))
    assert max(s.sd for s in stats(run)) > 0.3 and sat > 0.3
