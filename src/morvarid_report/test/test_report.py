"""report: per-line table, JSON, plots and --against on synthetic (simulated) bags."""

from __future__ import annotations

import json

import numpy as np
import pytest

from morvarid_bag import synthetic
from morvarid_report import report


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "sim"
    info = synthetic.write_survey_bag(path, n_lines=3, length=150.0, set_m=2.0, noise=0.05)
    return path, info


def _expected_true(info, k, lead_in, lead_out):
    tr = info["truth"]
    L = 150.0
    sel = (tr.line == k) & (tr.s >= lead_in) & (tr.s <= L - lead_out)
    e = tr.e[sel]
    mean = e.mean()
    return {
        "n": int(e.size),
        "min": e.min(),
        "max": e.max(),
        "mean": mean,
        "sd": np.sqrt(((e - mean) ** 2).mean()),
        "rmse": np.sqrt((e**2).mean()),
    }


def test_true_cross_track_statistics_match_the_prescribed_track(sim_bag):
    path, info = sim_bag
    rep = report.analyse(report.load_run(path), lead_in=10.0, lead_out=1.0)
    assert [ln.index for ln in rep.lines] == [0, 1, 2]
    assert [ln.direction for ln in rep.lines] == ["W->E", "E->W", "W->E"]
    for ln in rep.lines:
        want = _expected_true(info, ln.index, 10.0, 1.0)
        got = ln.truth
        assert got.n == want["n"]
        for key in ("min", "max", "mean", "sd", "rmse"):
            assert getattr(got, key) == pytest.approx(want[key], abs=1e-9), key
    # the paper's sign pattern for a set to the South: - on W->E lines, + on E->W
    means = [ln.estimate.mean for ln in rep.lines]
    assert means[0] < -1.5 and means[1] > 1.5 and means[2] < -1.5


def test_estimate_statistics_and_ekf_errors(sim_bag):
    path, info = sim_bag
    rep = report.analyse(report.load_run(path), lead_in=10.0, lead_out=1.0)
    tr = info["truth"]
    for ln in rep.lines:
        # estimate = truth + N(0, 0.05) per axis: same line statistics within the noise
        assert ln.estimate.mean == pytest.approx(ln.truth.mean, abs=0.02)
        assert ln.estimate.sd == pytest.approx(np.hypot(ln.truth.sd, 0.05), abs=0.02)
        assert abs(ln.estimate.n - ln.truth.n) <= 3
    # truth and estimate share stamps: the run's position error is exactly hypot(noise)
    err = np.hypot(info["est_x"] - tr.x, info["est_y"] - tr.y)
    assert rep.position_error.n == tr.t.size
    assert rep.position_error.rms == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-9)
    assert rep.position_error.max_abs == pytest.approx(err.max(), rel=1e-9)
    dpsi = np.degrees((info["est_psi"] - tr.psi + np.pi) % (2 * np.pi) - np.pi)
    assert rep.heading_error_deg.rms == pytest.approx(np.sqrt(np.mean(dpsi**2)), rel=1e-6)


def test_lead_in_leaves_out_the_start_of_each_line(sim_bag):
    path, info = sim_bag
    run = report.load_run(path)
    a = report.analyse(run, lead_in=10.0)
    b = report.analyse(run, lead_in=40.0)
    ds = 1.1 / 10.0  # m per sample
    for la, lb in zip(a.lines, b.lines, strict=True):
        assert la.truth.n - lb.truth.n == pytest.approx(30.0 / ds, abs=2)
        assert la.t_start < lb.t_start


def test_table_text_and_simulated_label(sim_bag, capsys):
    path, _ = sim_bag
    assert report.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "[SIMULATED run]" in out
    assert "lead-in 10 m" in out
    assert "True cross-track error (sim/ground_truth, simulated)" in out
    assert "EKF error against ground truth (simulated)" in out
    rows = [ln for ln in out.splitlines() if ln.strip().startswith(("1 W->E", "2 E->W", "3 W->E"))]
    assert len(rows) == 9  # three tables x three lines


def test_json_is_one_object_per_line(sim_bag, capsys):
    path, info = sim_bag
    assert report.main([str(path), "--json", "--lead-in", "10"]) == 0
    objs = json.loads(capsys.readouterr().out)
    assert [(o["index"], o["number"], o["direction"]) for o in objs] == [
        (0, 1, "W->E"), (1, 2, "E->W"), (2, 3, "W->E")]  # fmt: skip
    for o in objs:
        assert o["simulated"] is True and o["source"] == "simulated"
        assert set(o["estimate"]) == {"n", "range", "min", "max", "mean", "sd", "rmse"}
        assert o["truth"]["n"] > 1000
        assert o["ekf_position_error_m"]["rms"] < 0.2
        assert o["lead_in_m"] == 10.0
        est = o["estimate"]
        assert est["rmse"] ** 2 == pytest.approx(est["mean"] ** 2 + est["sd"] ** 2)


def test_plan_missing_falls_back_to_the_path(tmp_path):
    with_plan = tmp_path / "a"
    no_plan = tmp_path / "b"
    synthetic.write_survey_bag(with_plan, n_lines=2, length=100.0, seed=3)
    synthetic.write_survey_bag(no_plan, n_lines=2, length=100.0, seed=3, plan_topic=False)
    ra = report.analyse(report.load_run(with_plan))
    run_b = report.load_run(no_plan)
    assert run_b.plan is None
    rb = report.analyse(run_b)
    assert [ln.direction for ln in rb.lines] == ["W->E", "E->W"]
    for la, lb in zip(ra.lines, rb.lines, strict=True):
        assert lb.length == pytest.approx(la.length)
        assert lb.estimate.n == la.estimate.n
        assert lb.estimate.mean == pytest.approx(la.estimate.mean)


def test_namespaced_field_run_without_truth(tmp_path, capsys):
    path = tmp_path / "field"
    synthetic.write_survey_bag(path, n_lines=2, length=80.0, truth=False, label=False,
                               namespace="/morvarid")  # fmt: skip
    run = report.load_run(path)
    assert not run.simulated and run.truth is None
    rep = report.analyse(run)
    assert len(rep.lines) == 2 and rep.overall_truth is None and rep.position_error is None
    assert report.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "SIMULATED" not in out and "True cross-track" not in out


def test_against_puts_two_runs_side_by_side_with_plots(sim_bag, tmp_path, capsys):
    path, _ = sim_bag
    other = tmp_path / "other"
    synthetic.write_survey_bag(other, n_lines=3, set_m=0.5, truth=False, label=False, seed=9)
    plots = tmp_path / "plots"
    assert report.main([str(path), "--against", str(other), "--plots", str(plots)]) == 0
    out = capsys.readouterr().out
    assert "Side by side" in out and "A: sim (simulated)" in out and "B: other (recorded)" in out
    side = out[out.index("Side by side") :].splitlines()
    row1 = next(r for r in side if r.strip().startswith("1 W->E")).split()
    mean_a, mean_b = float(row1[2]), float(row1[3])
    assert mean_a == pytest.approx(-2.0, abs=0.1) and mean_b == pytest.approx(-0.5, abs=0.1)
    for name in ("track.png", "timeseries.png", "sd_per_line.png"):
        data = (plots / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert report.main([str(path), "--against", str(other), "--json"]) == 0
    objs = json.loads(capsys.readouterr().out)
    assert sorted({o["run"] for o in objs}) == [0, 1] and len(objs) == 6


def test_errors_are_clear(tmp_path, capsys):
    assert report.main([str(tmp_path / "nope")]) == 1
    assert "not a bag directory" in capsys.readouterr().err
    assert report.main([str(tmp_path), "--lead-in", "-1"]) == 2


def test_column_decoding_equals_rosbags_for_every_layout():
    """The report's fixed-layout Odometry/Float64 decoding against rosbags' deserialiser."""
    from morvarid_bag import bag

    rng = np.random.default_rng(4)
    items = []
    frames = [("map", "base_link"), ("odom", "base_lin"), ("m", ""), ("", "x" * 13)]
    for i in range(60):
        f, c = frames[i % len(frames)]
        v = rng.normal(size=7)
        t = 0.0 if i == 5 else 1000.0 + i * 0.05  # i == 5: no stamp -> log time
        msg = synthetic.odometry(t, v[0], v[1], v[2], v[3], v[4], v[5], frame=f, child=c)
        items.append((int(2e12) + i * 1000, synthetic.ser(msg, "nav_msgs/msg/Odometry")))

    def dec(raw):
        return bag.deserialize(raw, "nav_msgs/msg/Odometry")

    fast = report.odometry_array(items, dec)
    slow = np.asarray(report._odometry_slow(items, dec))
    order = np.argsort(fast[:, 0])
    assert fast.shape == slow.shape == (60, 10)
    np.testing.assert_allclose(fast[order], slow[np.argsort(slow[:, 0])], rtol=0, atol=1e-12)
    assert np.isclose(fast[:, 0], 2000.0, atol=1e-3).sum() == 1  # unstamped: its log time
    f_items = [(int(1e9) * i, synthetic.float64_msg(x)) for i, x in enumerate([3.5, -1.0, 7.25])]
    a = report.float64_array(f_items, lambda r: bag.deserialize(r, "std_msgs/msg/Float64"))
    assert a.tolist() == [[0.0, 3.5], [1.0, -1.0], [2.0, 7.25]]


def test_gaps_from_guidance_progress_are_listed_per_line(tmp_path, capsys):
    path = tmp_path / "gaps"
    gaps = [
        {"line": 1, "start_m": 28.8, "end_m": 48.0},
        {"line": 3, "start_m": 140.0, "end_m": None},
    ]
    synthetic.write_survey_bag(path, n_lines=3, length=150.0, gaps=gaps)
    assert report.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "Gaps: stretches of line skipped while avoiding obstacles" in out
    block = out.split("Gaps:")[1].splitlines()[1:]
    assert block[0].split() == ["1", "W->E", "28.8-48.0", "(19.2", "m)"]
    assert block[1].split() == ["2", "E->W", "none"]
    assert block[2].split() == ["3", "W->E", "140.0-open"]
    assert report.main([str(path), "--json"]) == 0
    objs = json.loads(capsys.readouterr().out)
    assert [o["gaps"] for o in objs] == [
        [{"start_m": 28.8, "end_m": 48.0}], [], [{"start_m": 140.0, "end_m": None}]]  # fmt: skip
    # a plan that re-runs them
    out_plan = tmp_path / "gaps.json"
    assert report.main([str(path), "--gap-plan", str(out_plan)]) == 0
    capsys.readouterr()
    rerun = json.loads(out_plan.read_text())
    assert len(rerun["lines"]) == 2 and rerun["schema"] == "morvarid.plan/1"
    assert rerun["lines"][0]["start"] == pytest.approx([28.8, 0.0], abs=1e-6)
    # the newest progress message with gaps wins; junk is skipped
    texts = ['{"gaps": [{"line": 1, "start_m": 1, "end_m": 2}]}', "not json", '{"x": 1}']
    assert report.gaps_from_progress(texts) == [{"line": 1, "start_m": 1, "end_m": 2}]
    assert report.gaps_from_progress([]) == []


def test_no_gaps_section_without_progress(sim_bag, capsys):
    path, _ = sim_bag
    assert report.main([str(path)]) == 0
    assert "Gaps:" not in capsys.readouterr().out
