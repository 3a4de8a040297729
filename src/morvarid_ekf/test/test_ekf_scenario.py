"""morvarid_ekf.scenario: one simulated closed-loop run, scored per line."""

from __future__ import annotations

import math

import pytest
from morvarid_ekf.scenario import Scenario, run_scenario


def test_a_scenario_is_reproducible_from_its_seed():
    sc = Scenario("alos", 0.0, 0.2, 2.0, seed=5, mission=None, lines=1, length=30.0)
    a, b = run_scenario(sc), run_scenario(sc)
    assert a["true_rmse"] == b["true_rmse"] and a["ekf_pos"] == b["ekf_pos"]
    c = run_scenario(Scenario("alos", 0.0, 0.2, 2.0, seed=6, mission=None, lines=1, length=30.0))
    assert c["ekf_pos"] != a["ekf_pos"]  # another seed: other sensor draws
    assert len(a["true_rmse"]) == 1 and 0.0 < a["true_rmse"][0] < 2.0
    assert 0.0 < a["ekf_pos"] < a["raw_pos"]  # the EKF beats its raw fixes on the line
    assert a["done"] is not None and math.isfinite(a["done"])


def test_truth_fed_and_the_current_across_separate_the_laws():
    kw = dict(current_north=0.2, estimator=False, mission=None, lines=1, length=30.0)
    los = run_scenario(Scenario("los", **kw))["true_rmse"][0]
    ilos = run_scenario(Scenario("ilos", **kw))["true_rmse"][0]
    assert "ekf_pos" not in run_scenario(Scenario("ilos", **kw))
    assert los > 2 * ilos  # LOS has no integral action against the cross current


@pytest.mark.parametrize(
    "kw, reason",
    [
        ({"algorithm": "pid"}, "algorithm must be one of"),
        ({"current_north": float("nan")}, "current_north must be finite"),
        ({"mission": None, "length": 5.0}, "boustrophedon needs"),
    ],
)
def test_bad_scenarios_are_refused(kw, reason):
    with pytest.raises(ValueError, match=reason):
        run_scenario(Scenario(**kw))


def test_obstacles_with_the_ekf_in_the_loop_keep_the_safety_radius():
    from pathlib import Path

    data = Path(__file__).resolve().parents[3] / "bench" / "data"
    sc = Scenario(
        mission=(data / "obstacle_survey.yaml").read_text(),
        obstacles=str(data / "obstacle_buoy_moored.yaml"),
        seed=1,
    )
    r = run_scenario(sc)
    assert r["done"] is not None
    assert min(r["obstacle_min"]) >= 3.0  # the avoidance's safety radius, true track
    assert [g["line"] for g in r["gaps"]] == [1]  # the buoy's stretch of line 1
    assert r["gaps"][0]["start_m"] < 36.5 and r["gaps"][0]["end_m"] > 40.5
