"""shore_state: the shore link's telemetry freshness and request bookkeeping (pure)."""

from __future__ import annotations

import math

import pytest
from morvarid_control.shore_state import Requests, Telemetry


def test_telemetry_sends_fresh_values_and_leaves_stale_ones_out():
    tel = Telemetry(stale_after=2.0)
    assert tel.fields(0.0) == {}
    tel.fix = (10.0, 36.9, 50.6, 2)
    tel.odom = (11.0, 5.0, -3.0, 0.0, 1.1)  # yaw 0 = East = heading 90 deg
    tel.depth["port"] = (9.0, 6.5)  # stale at t = 12
    tel.cte = (12.0, -0.4)
    tel.progress = {"t": 11.5, "line": 2, "lines": 3, "state": "line", "fraction": 0.5}
    kw = tel.fields(12.0)
    assert (kw["lat"], kw["lon"], kw["fix"]) == (36.9, 50.6, 2)
    assert kw["east"] == 5.0 and kw["heading_deg"] == pytest.approx(90.0)
    assert "depth_port" not in kw and kw["cte"] == -0.4
    assert kw["line"] == 2 and kw["fraction"] == 0.5
    assert "lat" not in tel.fields(12.5) and "line" not in tel.fields(14.0)


def test_telemetry_gives_the_target_of_the_current_line_from_the_plan():
    tel = Telemetry(stale_after=2.0)
    tel.plan = {"datum": {"lat": 37.0, "lon": 50.0, "alt": 0.0},
                "lines": [{"end": [0.0, 0.0]}, {"end": [0.0, 111.0]}]}  # fmt: skip
    tel.plan_id = 4
    tel.progress = {"t": 0.0, "line": 2}
    kw = tel.fields(1.0)
    assert kw["path_id"] == 4 and kw["target"][0] == pytest.approx(37.001, abs=1e-4)
    tel.progress = {}
    assert tel.fields(1.0)["target"] is None and math.isfinite(tel.fields(1.0)["path_id"])


def test_telemetry_carries_the_tracked_obstacles_nearest_first_in_lat_lon():
    from morvarid_common.obstacles import Track

    from morvarid_control import protocol as P

    tel = Telemetry(stale_after=2.0)
    tel.plan = {"datum": {"lat": 37.0, "lon": 50.0, "alt": 0.0}, "lines": []}
    tel.odom = (10.0, 0.0, 0.0, 0.0, 1.0)
    far, near = Track(0.0, 111.0, 2.0, 0.5, 0.0, 12.3, 7), Track(20.0, 0.0, 1.0, id=3)
    tel.obstacles = (10.0, [far, near, Track(math.nan, 0.0, 1.0, id=9)])
    obs = tel.fields(11.0)["obstacles"]
    assert [o["id"] for o in obs] == [3, 7]  # nearest first, the non-finite one left out
    assert obs[1]["lat"] == pytest.approx(37.001, abs=1e-4) and obs[1]["lon"] == 50.0
    assert obs[1]["radius"] == 2.0 and obs[1]["vx"] == 0.5 and obs[1]["age"] == 12.3
    assert "obstacles" not in tel.fields(12.5)  # stale: the message's empty list
    msg = P.telemetry_message(1, 11.0, **tel.fields(11.0))
    assert msg["obstacles"][0]["east"] == 20.0
    many = [Track(float(i), 0.0, 0.5, id=i) for i in range(P.MAX_OBSTACLES + 20)]
    assert len(P.obstacle_items(many, tel.plan["datum"])) == P.MAX_OBSTACLES


def test_requests_are_answered_by_id_once_and_time_out_with_the_reason():
    rq = Requests(request_timeout=3.0, mission_timeout=10.0)
    a = rq.to_arbiter(1, "c1", "start", now=0.0)
    b = rq.to_arbiter(2, "c2", "pause", now=1.0)
    assert a != b
    assert rq.arbiter_answer(a) == (1, "c1", "start")
    assert rq.arbiter_answer(a) is None and rq.arbiter_answer(7) is None  # once; not ours
    assert rq.expired(3.5) == []
    assert rq.expired(4.5) == [(2, "c2", "pause", "no answer from the mode arbiter within 3 s")]
    assert rq.pending == {}


def test_one_mission_request_at_a_time():
    rq = Requests(request_timeout=3.0, mission_timeout=10.0)
    assert rq.to_planner(1, "m1", now=0.0)
    assert not rq.to_planner(2, "m2", now=1.0)  # refused: one already pending
    assert rq.planner_answer() == (1, "m1") and rq.planner_answer() is None
    assert rq.to_planner(2, "m2", now=2.0)
    assert rq.expired(12.5) == [(2, "m2", "mission", "no answer from the planner within 10 s")]
    assert rq.mission is None


def test_previews_are_answered_by_id_and_time_out_as_the_planner_s():
    r = Requests(request_timeout=1.0, mission_timeout=5.0)
    pid = r.to_preview(3, "c1", now=0.0)
    assert r.preview_answer("not ours") is None
    assert r.preview_answer(pid) == (3, "c1")
    assert r.preview_answer(pid) is None  # answered once
    r.to_preview(4, "c2", now=0.0)
    assert r.expired(4.0) == []
    [(client, cid, name, why)] = r.expired(5.5)
    assert (client, cid, name) == (4, "c2", "preview") and "planner" in why


def test_telemetry_carries_the_guidance_time_left():
    tel = Telemetry(stale_after=2.0)
    tel.progress = {
        "t": 10.0,
        "line": 1,
        "lines": 3,
        "state": "line",
        "fraction": 0.4,
        "time_left_s": 321.0,
    }
    assert tel.fields(11.0)["time_left"] == 321.0
    assert "time_left" not in tel.fields(13.0)  # stale
