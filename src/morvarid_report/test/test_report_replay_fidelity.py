"""Replay fidelity: the play time line, the estimate comparison, and a shipped bag replayed.

The process test replays the first part of a shipped simulated bag (``bags/``) through
``morvarid launch replay`` (player, EKF, guidance, recorder on a leased domain) and
holds the replayed EKF estimate against the one recorded live: within 5 cm RMS (issue
7: "the same mission replayed from its bag reproduces the live EKF estimates within
5 cm RMS"). The replay starts where the live estimate starts and stops after
``PLAY_S`` s of bag time: the EKF is causal, so the first part of a replay is the
first part of the whole one.

If this test fails after a change of the EKF (its filter, its defaults), the shipped
bags hold the old filter's estimate: regenerate them (``bags/make_bags.py``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from morvarid_bag import bag, replay, synthetic
from morvarid_report import report

ROOT = Path(__file__).resolve().parents[3]
SHIPPED = ROOT / "bags" / "sim_caspian_run3"
RATE = 3.0  # sim s per wall s: a maximum, the player waits for the EKF when it lags (5 gave
# 0.111 m once in a fresh clone's CI beside a CPU hog, two graph runs and a demo)
PLAY_S = 150.0  # s of bag time replayed (transit, capture and most of line 1)
SETTLE_S = 10.0  # s of the common span left out: the two filters' initialisation


def _imu(t: float) -> bytes:
    ts = bag.typestore()
    Imu = ts.types["sensor_msgs/msg/Imu"]
    msg = Imu(
        header=synthetic._header(t, "imu_link"),
        orientation=ts.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=ts.types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.1),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=ts.types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=9.8),
        linear_acceleration_covariance=np.zeros(9),
    )
    return synthetic.ser(msg, "sensor_msgs/msg/Imu")


def test_header_stamp_from_the_cdr_bytes():
    raw = _imu(12.25)
    assert replay.header_stamp_ns(raw) == 12_250_000_000
    assert replay.has_header("sensor_msgs/msg/Imu") and replay.has_header("nav_msgs/msg/Path")
    assert not replay.has_header("std_msgs/msg/Float64")
    big = b"\x00\x00\x00\x00" + (7).to_bytes(4, "big") + (5).to_bytes(4, "big") + b"\x00" * 8
    assert replay.header_stamp_ns(big) == 7_000_000_005
    assert replay.header_stamp_ns(b"\x00\x01\x00") is None  # too short
    assert replay.header_stamp_ns(b"\x07\x01" + bytes(14)) is None  # not a CDR header


def test_timeline_plays_stamped_messages_at_their_stamps():
    """A recorder that lagged (log times late and bunched) does not reorder the stamps."""
    s = 1_000_000_000
    items = [  # in log order, as a bag gives them
        ("/imu/data", 11 * s + 600_000_000, _imu(11.5)),  # logged at once
        # the recorder lagged 2 s on these, then caught up: log order != stamp order
        ("/imu/data", 12 * s, _imu(10.0)),
        ("/imu/data", 12 * s, _imu(10.5)),
        ("/thrusters/port/thrust", 12 * s + 1, synthetic.float64_msg(1.0)),
        ("/imu/data", 12 * s + 2, _imu(11.0)),
        ("/mission/plan", 12 * s + 3, synthetic.string_msg("{}")),
    ]
    tl = replay.Timeline(["/imu/data"], "header", latched=["/mission/plan"])
    out = list(tl.play(items))
    times = [t for t, *_ in out]
    assert times == sorted(times)
    imu = [t for t, topic, *_ in out if topic == "/imu/data"]
    assert imu == [10 * s, int(10.5 * s), 11 * s, int(11.5 * s)]
    # the headerless thrust: its log time less the recorder's delay (median of the
    # stamped messages logged before it: 0.1, 2.0 and 1.5 s -> 1.5 s)
    (thrust,) = [t for t, topic, *_ in out if topic == "/thrusters/port/thrust"]
    assert thrust == 12 * s + 1 - int(1.5 * s)
    # "log" timing: the recorded log order; "received": log times, at most 0.9 s late
    assert [t for t, *_ in replay.Timeline(["/imu/data"], "log").play(items)] == sorted(
        t for _, t, _ in items
    )
    rec = [t for t, topic, *_ in replay.Timeline(["/imu/data"], "received").play(items)]
    assert rec[0] == int(10.9 * s) and max(rec) <= 12 * s + 3
    with pytest.raises(ValueError):
        replay.Timeline([], "later")


def test_timeline_window_on_log_time_keeps_the_latched_plan():
    s = 1_000_000_000
    items = [("/mission/plan", 1 * s, synthetic.string_msg("{}"))]
    items += [("/imu/data", int((2 + 0.1 * k) * s), _imu(2 + 0.1 * k)) for k in range(50)]
    tl = replay.Timeline(
        ["/imu/data"], start_log_ns=4 * s, stop_ns=6 * s, latched=["/mission/plan"]
    )
    out = list(tl.play(items))
    assert out[0][1] == "/mission/plan" and out[0][0] == 4 * s  # sent at the window start
    imu = [t for t, topic, *_ in out if topic == "/imu/data"]
    assert imu[0] == 4 * s and imu[-1] < 6 * s and len(imu) == 20
    assert tl.skipped == 20


def test_compare_estimates_on_synthetic_runs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    synthetic.write_survey_bag(a, n_lines=1, length=40.0, rate=10.0, seed=3)
    synthetic.write_survey_bag(b, n_lines=1, length=40.0, rate=10.0, seed=3, set_m=0.3)
    same = report.compare_estimates(a, a)
    assert same["n"] > 100 and same["coverage"] == 1.0
    assert same["position_rms_m"] == 0.0 and same["heading_rms_deg"] == pytest.approx(0, abs=1e-9)
    ra = report.load_run(a)
    rb = report.load_run(b)
    diff = report.compare_estimates(ra, rb, skip_s=1.0)
    # B's track is A's set 0.3 m across the line (plus its own noise draws)
    d = np.hypot(ra.est.x - np.interp(ra.est.t, rb.est.t, rb.est.x),
                 ra.est.y - np.interp(ra.est.t, rb.est.t, rb.est.y))  # fmt: skip
    keep = (ra.est.t >= max(ra.est.t[0], rb.est.t[0]) + 1.0) & (ra.est.t <= rb.est.t[-1])
    assert diff["position_rms_m"] == pytest.approx(math.sqrt(np.mean(d[keep] ** 2)), rel=1e-6)
    assert diff["t_start"] == pytest.approx(max(ra.est.t[0], rb.est.t[0]) + 1.0)
    text = report.format_comparison(diff)
    assert "pos RMS" in text and f"{diff['position_rms_m']:.3f}" in text


def _replay_sets(path: Path) -> list[str]:
    """The EKF settings the live run used (bags/make_bags.py labels them)."""
    with bag.BagReader(path) as r:
        sets = r.custom_data.get("morvarid.replay_sets", "")
    out = []
    for item in filter(None, sets.split(";")):
        out += ["--set", item]
    return out


def test_replay_of_a_shipped_bag_reproduces_its_live_estimate(launch):
    assert SHIPPED.is_dir(), f"{SHIPPED} missing: run bags/make_bags.py"
    run = launch(
        "replay",
        str(SHIPPED),
        "--rate",
        str(RATE),
        "--play-duration",
        str(PLAY_S),
        *_replay_sets(SHIPPED),
    )
    code = run.wait(timeout=240)
    assert code == 0, run.output()[-3000:]
    replayed = run.run_dir / "bag"
    with bag.BagReader(replayed) as r:
        assert r.simulated  # a replay of a simulated run is simulated
        assert r.custom_data["morvarid.replay_of"] == str(SHIPPED)
    c = report.compare_estimates(SHIPPED, replayed, skip_s=SETTLE_S)
    full = report.compare_estimates(SHIPPED, replayed)
    msg = report.format_comparison(c) + "\n" + report.format_comparison(full)
    assert c["span_s"] > PLAY_S - SETTLE_S - 15.0, msg
    assert c["coverage"] > 0.99, msg
    assert c["position_rms_m"] < 0.05, msg
    assert c["heading_rms_deg"] < 0.5, msg
    assert full["position_rms_m"] < 0.10, msg  # the initialisation transient included
