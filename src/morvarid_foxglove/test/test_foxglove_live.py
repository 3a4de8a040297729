"""Pure tests of the Foxglove conversion: each message is encoded by the SDK and decoded
again with the schema the SDK gives (protobuf), as Foxglove reads it. SIMULATED inputs."""

from __future__ import annotations

import json
import math

import pytest
from foxglove.messages import GeoJson, LocationFix, Odometry, SceneUpdate
from morvarid_common import geodesy
from morvarid_foxglove.config import FoxgloveConfig
from morvarid_foxglove.live import LiveGraph, Track
from morvarid_foxglove.testing import PLAN, message_class

DATUM = PLAN["datum"]


def roundtrip(msg):
    schema = type(msg).get_schema()
    return message_class(schema.name, schema.data).FromString(msg.encode())


def test_a_fix_becomes_a_location_fix_that_says_its_source():
    live = LiveGraph(simulated=True)
    fix = live.fix(
        12.25, 36.8566, 53.3691, 1.5, 0, cov=[0.09, 0, 0, 0, 0.09, 0, 0, 0, 0.25], cov_type=2
    )
    assert isinstance(fix, LocationFix)
    m = roundtrip(fix)
    assert (m.latitude, m.longitude, m.altitude) == (36.8566, 53.3691, 1.5)
    assert (m.timestamp.seconds, m.timestamp.nanos) == (12, 250_000_000)
    assert list(m.position_covariance)[8] == 0.25 and m.position_covariance_type == 2
    assert {kv.key: kv.value for kv in m.metadata} == {"source": "simulation"}
    assert {kv.value for kv in roundtrip(LiveGraph(False).fix(1, 36.0, 53.0, 0, 0)).metadata} == {
        "boat"
    }


def test_no_fix_and_nan_give_nothing_and_are_counted():
    live = LiveGraph(simulated=True)
    assert live.fix(1.0, 36.0, 53.0, 0.0, -1) is None
    assert live.fix(1.0, float("nan"), 53.0, 0.0, 0) is None
    assert live.counters["no_fix"] == 2 and not live.track.points


def test_the_track_keeps_a_point_per_spacing_and_is_bounded():
    tr = Track(spacing=0.5, max_points=10)
    lat0, lon0 = 36.8565, 53.369
    dlat = 0.1 / 111_000  # about 0.1 m north per step
    kept = sum(tr.add(lat0 + k * dlat, lon0) for k in range(200))
    assert 30 <= kept <= 45  # 20 m in 0.1 m steps, a point per 0.5 m or a little more
    assert len(tr.points) == 10 and tr.points[-1][0] > lat0 + 150 * dlat


def test_the_plan_becomes_geojson_lines_in_lon_lat_order_with_the_active_one():
    live = LiveGraph(simulated=True)
    live.progress({"line": 2})
    geo = live.plan(PLAN)
    assert isinstance(geo, GeoJson)
    fc = json.loads(roundtrip(geo).geojson)
    kinds = [f["properties"]["kind"] for f in fc["features"]]
    assert kinds == ["path", "survey line", "survey line"]
    line1 = fc["features"][1]
    (lon_a, lat_a), (lon_b, lat_b) = line1["geometry"]["coordinates"]
    assert lat_a == pytest.approx(DATUM["lat"], abs=1e-9) and lon_a == pytest.approx(DATUM["lon"])
    assert lat_b == pytest.approx(DATUM["lat"], abs=1e-6)  # due east, 40 m
    e, n, _ = geodesy.geodetic_to_enu(lat_b, lon_b, 0.0, (DATUM["lat"], DATUM["lon"], 0.0))
    assert (float(e), float(n)) == pytest.approx((40.0, 0.0), abs=1e-3)  # the plan's ENU end
    assert [f["properties"]["active"] for f in fc["features"][1:]] == [False, True]
    assert all(f["properties"]["source"] == "simulation" for f in fc["features"])


def test_an_unusable_plan_is_counted_not_raised():
    live = LiveGraph(simulated=False)
    assert live.plan({"lines": []}) is None  # no datum
    assert live.plan({"datum": DATUM, "lines": [{"start": [0.0]}]}) is None
    assert live.counters["bad_plan"] == 2 and live.plan_geojson() is None


def test_the_scene_has_the_boat_the_lines_and_the_trail_in_the_map_frame():
    live = LiveGraph(simulated=True)
    live.plan(PLAN)
    live.progress({"line": 1})
    for k in range(10):
        odom = live.odometry(10.0 + k, 1.0 * k, 2.0, math.pi / 2, 1.0, 0.0, 0.01)
    assert isinstance(odom, Odometry)
    o = roundtrip(odom)
    assert (o.frame_id, o.body_frame_id, o.pose.position.x) == ("map", "base_link", 9.0)
    assert o.pose.orientation.z == pytest.approx(math.sin(math.pi / 4))
    scene = live.scene(20.0)
    assert isinstance(scene, SceneUpdate)
    s = roundtrip(scene)
    ents = {e.id: e for e in s.entities}
    assert set(ents) == {"boat", "survey_lines", "trail"}
    assert all(e.frame_id == "map" for e in s.entities)
    boat = ents["boat"]
    assert boat.cubes[0].pose.position.x == 9.0 and boat.arrows[0].pose.position.y == 2.0
    lines = ents["survey_lines"].lines
    assert [(p.x, p.y) for p in lines[1].points] == [(40.0, 15.0), (0.0, 15.0)]
    assert lines[0].color.r > 0.8 and lines[1].color.g > lines[1].color.r  # line 1 active (red)
    assert len(ents["trail"].lines[0].points) == 10
    assert {kv.value for kv in boat.metadata} == {"simulation"}


def test_the_server_address_must_be_loopback():
    FoxgloveConfig().validate()
    FoxgloveConfig(address="::1", port=0).validate()
    with pytest.raises(ValueError, match="loopback only"):
        FoxgloveConfig(address="0.0.0.0").validate()
    with pytest.raises(ValueError, match="scene_rate"):
        FoxgloveConfig(scene_rate=0.0).validate()
