"""The runner: pool = one process, resumable after a stop or a kill, failures recorded.

Points are short truth-fed closed-loop runs (simulated, a fraction of a second each).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml
from morvarid_campaign.cli import main, run_campaign
from morvarid_campaign.points import Point, expand
from morvarid_campaign.runner import read_records, run_points
from morvarid_campaign.spec import SpecError, spec_from_dict

from morvarid_campaign import tasks


def test_pool_and_one_process_give_the_same_table(sweep_spec, tmp_path):
    a = run_campaign(sweep_spec, tmp_path / "pool", workers=2, progress=False)
    b = run_campaign(sweep_spec, tmp_path / "serial", workers=0, progress=False)
    assert a["complete"] and a["ok"] == 16 and a["failed"] == 0
    assert a["table_sha256"] == b["table_sha256"]
    t = pq.read_table(tmp_path / "pool" / "results.parquet")
    assert t.num_rows == 16 and t["index"].to_pylist() == list(range(16))
    assert {"rmse_line0", "rmse_max", "rmse_mean", "est_rmse_max", "wall_s"} <= set(t.column_names)
    assert t["simulated"].to_pylist() == [True] * 16  # the label beside every row
    assert t.schema.metadata[b"morvarid.label"] == b"simulated"
    assert (tmp_path / "pool" / "results.csv").read_text().count("\n") == 17
    for f in (
        "summary.md",
        "summary.json",
        "plots/heatmap_rmse_max.png",
        "plots/heatmap_rmse_mean.png",
    ):
        assert (tmp_path / "pool" / f).stat().st_size > 0
    md = (tmp_path / "pool" / "summary.md").read_text()
    assert "simulated" in md and "| alos | 0.2 |" in md
    # the current hurts LOS (no integral action) more than ALOS, at both misalignments
    sens = json.loads((tmp_path / "pool" / "summary.json").read_text())["sensitivity"]["rmse_max"]
    los, alos = (sens["panels"][k]["mean"] for k in ("los", "alos"))
    assert los[1][0] > 2 * alos[1][0] and los[1][1] > 2 * alos[1][1]


def test_a_stopped_campaign_resumes_to_the_uninterrupted_table(sweep_spec, tmp_path):
    full = run_campaign(sweep_spec, tmp_path / "full", workers=2, progress=False)
    out = tmp_path / "resumed"
    part = run_campaign(sweep_spec, out, workers=2, progress=False, limit=5)
    assert not part["complete"] and len(read_records(out)) == 5
    ran = []
    run_points(expand(sweep_spec), out, workers=2, progress=False, on_record=ran.append)
    assert len(ran) == 11  # the 5 finished points were not run again
    again = run_campaign(sweep_spec, out, workers=2, progress=False)
    assert again["complete"] and again["table_sha256"] == full["table_sha256"]


def test_a_killed_campaign_resumes_to_the_uninterrupted_table(sweep_spec, small_sweep, tmp_path):
    d = small_sweep(replicates=3)
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(yaml.safe_dump(d))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "morvarid_campaign", str(spec_file), "--out", str(out)]
    proc = subprocess.Popen([*cmd, "--workers", "2", "--no-progress"], start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(read_records(out)) < 6 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers, mid-way
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    done = len(read_records(out))
    assert 6 <= done < 24, done
    assert main([str(spec_file), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    recs = [json.loads(x) for x in (out / "points.jsonl").read_text().splitlines() if x.strip()]
    ids = [r["id"] for r in recs if "id" in r]
    assert len(set(ids)) == 24 and len(ids) <= 24 + 2  # at most the points in flight twice
    full = run_campaign(spec_from_dict(d), tmp_path / "full", workers=2, progress=False)
    assert json.loads((out / "summary.json").read_text())["table_sha256"] == full["table_sha256"]


def test_failing_points_are_recorded_and_not_fatal(small_sweep, tmp_path):
    d = small_sweep(replicates=1)
    d["sweep"]["fixed"].pop("length")
    d["sweep"]["parameters"]["length"] = [25.0, 5.0]  # 5 m < the 10 m lead-in: refused
    s = run_campaign(spec_from_dict(d), tmp_path / "o", workers=2, progress=False)
    assert s["complete"] and s["failed"] == 8 and s["ok"] == 8
    t = pq.read_table(tmp_path / "o" / "results.parquet").to_pydict()
    for length, status, err in zip(t["length"], t["status"], t["error"], strict=True):
        assert (status == "ok") == (length == 25.0)
        assert length == 25.0 or err.startswith("ValueError: boustrophedon needs")
    assert "## Failures" in (tmp_path / "o" / "summary.md").read_text()


def _die(args, _out):
    if args["die"]:
        os._exit(3)  # a worker that dies (a segfault, the OOM killer)
    return {"value": float(args["x"])}


def test_a_dying_worker_fails_only_its_point(tmp_path, monkeypatch):
    monkeypatch.setitem(tasks.TASKS, "die", _die)  # fork: the workers see it
    pts = [Point(i, f"p{i}", "die", {"x": i}, {"x": i, "die": i == 3}, i) for i in range(8)]
    recs = run_points(pts, tmp_path, workers=2, progress=False)
    assert len(recs) == 8
    assert recs["p3"]["status"] == "error" and "worker process died" in recs["p3"]["error"]
    assert all(recs[f"p{i}"]["value"] == i for i in range(8) if i != 3)


def test_cli_refuses_a_bad_spec(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("sweep: {mode: grid, parameters: {wind: [1]}}\n")
    assert main([str(f), "--out", str(tmp_path / "o")]) == 2
    assert "unknown parameter 'wind'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_batch_reports_bags_and_records_what_bathy_refuses(tmp_path):
    from morvarid_report.report import analyse, load_run

    bags = Path(__file__).resolve().parents[3] / "bags"
    spec = spec_from_dict(
        {
            "kind": "batch",
            "batch": {
                "jobs": [
                    {"task": "report", "bag": "sim_caspian_run1"},
                    {"task": "report", "bag": "no_such_bag"},
                    {"task": "bathy", "bags": ["sim_caspian_run1"], "options": {"method": "mean"}},
                ]
            },
        },
        bags,
    )
    s = run_campaign(spec, tmp_path, workers=2, progress=False)
    assert s["complete"] and s["ok"] == 1 and s["failed"] == 2
    t = pq.read_table(tmp_path / "results.parquet").to_pydict()
    want = analyse(load_run(bags / "sim_caspian_run1"))
    assert t["rmse_overall"][0] == want.overall.rmse and t["lines"][0] == len(want.lines)
    assert t["true_rmse_overall"][0] == want.overall_truth.rmse
    assert t["simulated"] == [True, None, None] and t["source"][0] == want.run.source
    assert "not a bag directory" in t["error"][1]
    assert "no sonar" in t["error"][2]  # the bathy command's own reason (these bags have none)


def test_a_batch_identifies_the_hull_of_a_simulated_bag(tmp_path):
    from morvarid_ident import manoeuvres as mn
    from morvarid_ident import scenarios as sc
    from morvarid_ident import simbag

    bag = tmp_path / "bags" / "zigzag"
    m = mn.sequence(mn.speed_steps(levels=(40.0, 100.0), step=25.0), mn.zigzag(cycles=2))
    t, s, c = simbag.record_manoeuvre(m, sc.TRUE_DIAGONAL, env=sc.SEA)
    simbag.write_bag(bag, t, s, c, meta=simbag.truth_meta(sc.TRUE_DIAGONAL, sc.THRUSTERS_150N,
                                                          sc.SEA))  # fmt: skip
    spec = spec_from_dict(
        {"kind": "batch", "batch": {"jobs": [{"task": "identify", "bag": "zigzag"}]}},
        tmp_path / "bags",
    )
    s = run_campaign(spec, tmp_path / "out", workers=0, progress=False)
    assert s["complete"] and s["ok"] == 1, s
    t = pq.read_table(tmp_path / "out" / "results.parquet").to_pydict()
    assert t["simulated"] == [True]
    true_m11 = sc.TRUE_DIAGONAL.m11
    assert abs(t["m11"][0] - true_m11) <= 0.05 * true_m11 and t["m11.identified"] == [True]
    assert t["m11.se"][0] > 0 and (tmp_path / "out" / "jobs").is_dir()


def test_a_torn_last_line_is_skipped_and_does_not_swallow_the_next(sweep_spec, tmp_path):
    pts = expand(sweep_spec)[:3]
    run_points(pts[:1], tmp_path, workers=0, progress=False)
    with (tmp_path / "points.jsonl").open("a") as f:
        f.write('{"id": "' + pts[1].id + '", "status": "o')  # killed mid-write
    assert set(read_records(tmp_path)) == {pts[0].id}
    run_points(pts, tmp_path, workers=0, progress=False)
    assert set(read_records(tmp_path)) == {p.id for p in pts}


def test_a_graph_sample_runs_a_sweep_point_through_morvarid_launch_sim(tmp_path):
    mission = Path(__file__).parent / "data" / "small_box.yaml"
    spec = spec_from_dict(
        {
            "kind": "sweep",
            "sweep": {
                "mode": "grid",
                "parameters": {"algorithm": ["alos"], "current_north": [0.1]},
                "fixed": {"mission": str(mission)},
                "graph_sample": 1,
                "graph_speedup": 8.0,
            },
        },
        tmp_path,
    )
    pts = expand(spec)
    assert [p.task for p in pts] == ["closed_loop", "graph"]
    assert pts[1].params["of"] == pts[0].id and pts[1].seed == pts[0].seed
    s = run_campaign(spec, tmp_path / "out", workers=0, progress=False)
    assert s["complete"] and s["ok"] == 2, s
    t = pq.read_table(tmp_path / "out" / "results.parquet").to_pydict()
    assert t["task"] == ["closed_loop", "graph"] and t["simulated"] == [True, True]
    pure, graph = t["rmse_max"]
    assert 0.0 < graph < 1.0 and 0.0 < pure < 1.0  # both hold the short lines in 0.1 m/s
    run = tmp_path / "out" / "jobs"
    assert any(run.rglob("launch.log")) and any(run.rglob("metadata.yaml"))
    with pytest.raises(SpecError, match="needs one mission file"):
        spec_from_dict({"sweep": {"parameters": {"algorithm": ["los"]},
                                  "fixed": {"mission": None}, "graph_sample": 1}})  # fmt: skip
