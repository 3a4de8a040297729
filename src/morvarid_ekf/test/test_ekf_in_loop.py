"""The real EKF inside the pure closed loop, in a current with a misaligned thruster pair.

SIMULATED: ``morvarid_guidance.closed_loop`` with ``in_loop.LoopEstimator`` (the sensors'
errors of ``sim_hull_node``), the field mission, ILOS, 0.2 m/s across the lines (North)
and 2 deg of thruster misalignment: the scenario of issue 12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_ekf.in_loop import LoopEstimator
from morvarid_guidance.closed_loop import run_closed_loop
from morvarid_guidance.line_stats import line_statistics
from morvarid_guidance.mission import load_mission
from morvarid_guidance.planner import plan_survey
from morvarid_guidance.planner_node import resolve_mission_file
from morvarid_model.environment import EnvironmentParams
from morvarid_model.thrusters import ThrusterParams

from morvarid_ekf.config import EkfConfig

MIS = math.radians(2.0)


def _run(cfg: EkfConfig, seed: int = 2, alg: str = "ilos", start=None):
    """``start``: (x, y, yaw) at rest, the plan then made from there as planner_node
    makes it; None: ``closed_loop.default_start``, on the first line's run-up."""
    boat = None if start is None else start[:2]
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")), boat=boat)
    est = LoopEstimator(cfg, seed=seed)
    r = run_closed_loop(
        plan,
        alg,
        env=EnvironmentParams(current_north=0.2, seed=seed),
        thrusters=ThrusterParams(misalignment=MIS),
        dt=0.02,
        estimator=est,
        x0=None if start is None else [*start, 0.0, 0.0, 0.0],
    )
    lines = np.where(r.segment_code == 2, r.line, -1)
    true = line_statistics(r.xy, plan, lines)
    r.seen = line_statistics(r.estimates[:, :2], plan, lines)
    on = r.segment_code == 2
    pe = r.estimates[on, :2] - r.xy[on]
    ekf_rms = float(np.sqrt(np.mean(np.sum(pe * pe, axis=1))))
    return r, est, true, ekf_rms


def test_default_ekf_holds_the_lines_in_a_current_with_a_misaligned_pair():
    r, est, true, ekf_rms = _run(EkfConfig())
    assert r.done_time is not None
    assert len(true) == 3
    for s in true:
        assert s.rmse < 0.4, s
    # better than the raw receiver by more than 2x, in the same run
    assert ekf_rms < 0.5 * est.raw_fix_rms, (ekf_rms, est.raw_fix_rms)
    x = est.full_state()
    lay = est.est.layout
    # the filter found the current (earth frame) and the misalignment (body frame)
    assert x[lay.c + 1] == pytest.approx(0.2, abs=0.02)
    assert x[lay.c] == pytest.approx(0.0, abs=0.02)
    assert x[lay.k + 1] == pytest.approx(math.sin(MIS), abs=0.005)
    assert est.est.pd_repairs == 0


def test_without_the_current_states_the_same_run_loses_the_line():
    """The configuration that was the default before issue 12: metres off the line."""
    _, _, true, ekf_rms = _run(EkfConfig(water_current=False, thrust_bias=False))
    assert max(s.rmse for s in true) > 2.0
    assert ekf_rms > 2.0


def test_the_first_line_holds_from_the_sim_profiles_start():
    """Issue 12: from ``morvarid launch sim``'s start (12 m to the side of the path start,
    at rest, yaw 0.4 rad: a transit with a sharp corner onto the run-up) line 1 was lost
    in every graph run, 0.51-2.27 m estimate RMSE; this loop gave 0.61 m (seed 3, ALOS).
    The cause was the guidance's: feed-forwards on the velocity over ground and a transit
    leg that wound the crab up the wrong way (``test_guidance_current``)."""
    r, est, true, ekf_rms = _run(EkfConfig(), seed=3, alg="alos", start=(-20.0, -12.0, 0.4))
    assert r.done_time is not None
    assert len(r.seen) == 3 and len(true) == 3
    for s in r.seen:
        assert s.rmse <= 0.25, s  # what the guidance holds: the estimate about the line
    for s in true:
        assert s.rmse <= 0.4, s  # seed 3's receiver bias is 0.4-0.5 m per axis (3 sigma)
    assert ekf_rms < 0.5 * est.raw_fix_rms, (ekf_rms, est.raw_fix_rms)
