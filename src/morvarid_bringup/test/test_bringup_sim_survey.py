"""Process-level: the whole simulated graph surveys an area of one's own to its end.

`morvarid launch sim` with `corner_ns.yaml` (two 50 m North-South lines, at East 0 and
East 20; the boat starts at (-20, -12) m beside the south-west corner). Every node of
the sim profile (simulated hull, the real drivers on its ptys, EKF, planner, guidance,
mixer, mode arbiter, shore link, bathy, recorder) starts, the mission completes (the
launcher exits 0 because the guidance finished), the bag is labelled simulated and
`morvarid report` finds both lines with sane statistics. The planner gets the mission
before the EKF has a position, waits for the first one and starts at the path end
nearest the boat: the first surveyed line is the western one, run South to North, and
the transit to it is no longer than the way to that line's run-up (not the 40 m to the
eastern line's end the default order would start at). One run for both claims: each
graph run costs a minute of the suite.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import yaml
from morvarid_bag.bag import BagReader

MISSION = Path(__file__).parent / "data" / "missions" / "corner_ns.yaml"
BOAT = (-20.0, -12.0)  # the sim profile's x0
RUN_UP = 16.0  # guidance transit_run_up default


def test_sim_profile_surveys_an_area_from_the_line_nearest_the_boat_to_the_end(launch):
    run = launch(
        "sim",
        "--mission",
        str(MISSION),
        "--speedup",
        "4",
        "--shore-port",
        "0",
        "--duration",
        "500",
    )
    # the mission's end, or the wall-clock cap on a machine far too loaded for 4x (the
    # first line takes about 80 s of sim time): the bag is closed either way
    code = run.wait(timeout=560)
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
    graph_log = (run.run_dir / "logs" / "graph.log").read_text(errors="replace")
    assert "waits for the boat's position" in graph_log  # the mission came before the fix
    assert "end of the area (the path end nearest the boat" in graph_log

    bag = BagReader(run.run_dir / "bag")
    plans = [bag.decode(t, raw).data for t, _, raw in bag.messages(["/mission/plan"])]
    plan = json.loads(plans[-1])
    first = plan["lines"][0]
    assert abs(first["start"][0]) < 1e-6 and first["direction"] == "S->N", first
    start = plan["start"]
    assert "nearest the boat" in start["text"] and start["end"].startswith("S")
    bx, by = start["boat"]
    assert math.hypot(bx - BOAT[0], by - BOAT[1]) < 2.0  # the boat's position then
    fx, fy = start["first_point"]
    assert start["distance_m"] < 25.0

    # ground truth from the start until the guidance first reports the survey path
    first_on_path = None
    for _, log_ns, raw in bag.messages(["/guidance/progress"]):
        p = json.loads(bag.decode("/guidance/progress", raw).data)
        if p.get("state") == "running" and p.get("segment") in ("lead_in", "line"):
            first_on_path = log_ns
            break
    assert first_on_path is not None
    travelled, prev = 0.0, None
    for _, log_ns, raw in bag.messages(["/sim/ground_truth"]):
        if log_ns > first_on_path:
            break
        q = bag.decode("/sim/ground_truth", raw).pose.pose.position
        if prev is not None:
            travelled += math.hypot(q.x - prev[0], q.y - prev[1])
        prev = (q.x, q.y)
    # the guidance's transit: to a point RUN_UP behind the first point, then along
    # the line's direction (North) to it
    leg = math.hypot(fx - bx, fy - RUN_UP - by) + RUN_UP
    print(
        f"transit: {travelled:.1f} m travelled, planned {leg:.1f} m, first point "
        f"{start['distance_m']:.1f} m from the boat; the eastern line's start is "
        f"{math.hypot(20.0 - bx, -10.0 - by):.1f} m away"
    )
    # plus the turn from the start heading (0.4 rad, away from the run-up point): at
    # most a half circle of the 10 m turning diameter, about 16 m
    assert travelled <= leg + 16.0
    assert travelled < math.hypot(20.0 - bx, -10.0 - by) + RUN_UP  # not the far line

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
    # the western line from the south, then the eastern one back
    assert [ln["direction"] for ln in lines] == ["S->N", "N->S"]
    for ln in lines:
        assert ln["simulated"] is True
        truth = ln["truth"]
        # calm simulated water, ALOS guidance on the EKF estimate: decimetres
        assert truth["n"] > 20
        assert truth["sd"] < 0.5 and abs(truth["mean"]) < 0.5, ln
