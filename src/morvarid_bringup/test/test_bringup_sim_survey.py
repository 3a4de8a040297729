"""Process-level: the whole simulated graph runs a short survey to its end and reports it.

`morvarid launch sim` with a short two-line mission: every node of the sim profile
(simulated hull, the four real drivers on its ptys, EKF, planner, guidance, mixer,
mode arbiter, shore link, recorder) starts, the mission completes (the launcher exits
0 because the guidance finished), the recorder's bag is labelled simulated, and
`morvarid report` finds both lines with sane statistics.
"""

import json
import subprocess
import sys
from pathlib import Path

import yaml

MISSION = Path(__file__).parent / "data" / "missions" / "short_box.yaml"


def test_sim_profile_surveys_a_short_mission_to_the_end(launch, tmp_path):
    run = launch(
        "sim",
        "--mission",
        str(MISSION),
        "--speedup",
        "3",
        "--shore-port",
        "0",
        "--duration",
        "400",
        # start near the first line so the test spends its time surveying
        "--set",
        "sim_hull.x0=[-12.0, -3.0]",
        "--set",
        "sim_hull.yaw0=0.0",
    )
    code = run.wait(timeout=450)
    out = run.output()
    assert code == 0, out[-4000:]
    assert "node guidance finished (exit 0): ending the run" in out
    assert (run.run_dir / "launch_result.txt").read_text().startswith("exit 0:")
    meta = yaml.safe_load((run.run_dir / "bag" / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["custom_data"]["morvarid.source"] == "simulated"
    topics = {t["topic_metadata"]["name"] for t in info["topics_with_message_count"]}
    for needed in (
        "/odometry/filtered",
        "/sim/ground_truth",
        "/mission/plan",
        "/gnss/fix",
        "/thrusters/port/thrust",
        "/guidance/cross_track_error",
        "/control_mode",
    ):
        assert needed in topics, needed
    rep = subprocess.run(
        [
            sys.executable,
            "-m",
            "morvarid_bringup.cli",
            "report",
            str(run.run_dir / "bag"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert rep.returncode == 0, rep.stderr
    lines = json.loads(rep.stdout)
    assert [ln["direction"] for ln in lines] == ["W->E", "E->W"]
    for ln in lines:
        assert ln["simulated"] is True
        truth = ln["truth"]
        # calm simulated water, ALOS guidance on the EKF estimate: decimetres
        assert truth["n"] > 50
        assert truth["sd"] < 0.5 and abs(truth["mean"]) < 0.5, ln
