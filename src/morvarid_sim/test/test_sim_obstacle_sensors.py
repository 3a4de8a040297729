"""The simulated lidar and ultrasonic ring: ranges against circles, polygons and the
shore, the mounts of the vessel file, and the error model's rates (pure, fast)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_common.obstacles import Circle, Polygon
from morvarid_model.seabed import ShelfParams, ShelfSeabed
from morvarid_sim.obstacle_sensors import (
    Lidar,
    LidarParams,
    ShoreMap,
    UltrasonicParams,
    UltrasonicRing,
    cast,
)
from morvarid_sim.world import make_world

from morvarid_sim.config import SimConfig, parse_mounts

EXACT = LidarParams(noise=0.0, dropout_rate=0.0, spurious_rate=0.0)


def beam(params: LidarParams, bearing: float) -> int:
    """Index of the beam nearest ``bearing`` (rad, sensor frame)."""
    a = params.angles()
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (a - bearing))))))


def test_a_circle_is_seen_at_its_edge_and_bearing_from_the_mount():
    lidar = Lidar(EXACT, mount=(0.5, 0.0, 0.0))
    r = lidar.scan((0.0, 0.0, 0.0), [Circle(10.5, 0.0, 1.0)])
    assert r[beam(EXACT, 0.0)] == pytest.approx(9.0, abs=1e-6)
    # the boat turned to North: the buoy now lies on the right (bearing -90 deg)
    r = lidar.scan((0.0, 0.0, math.pi / 2), [Circle(10.0, 0.5, 1.0)])
    assert r[beam(EXACT, -math.pi / 2)] == pytest.approx(9.0, abs=1e-6)
    assert np.isinf(r[beam(EXACT, math.pi / 2)])  # nothing on the left


def test_a_polygon_the_nearest_of_two_and_the_range_limit():
    lidar = Lidar(EXACT)
    pier = Polygon(((5.0, -2.0), (8.0, -2.0), (8.0, 2.0), (5.0, 2.0)))
    near = Circle(3.0, 0.0, 0.5)
    assert lidar.scan((0, 0, 0), [pier])[beam(EXACT, 0.0)] == pytest.approx(5.0)
    assert lidar.scan((0, 0, 0), [pier, near])[beam(EXACT, 0.0)] == pytest.approx(2.5)
    far = Circle(40.0, 0.0, 1.0)
    assert np.all(np.isinf(lidar.scan((0, 0, 0), [far])))


def test_a_moving_vessel_is_where_its_velocity_puts_it():
    lidar = Lidar(EXACT)
    boat = Circle(0.0, 10.0, 2.0, vx=1.0)
    assert lidar.scan((0, 0, 0), [boat], t=0.0)[beam(EXACT, math.pi / 2)] == pytest.approx(8.0)
    r = lidar.scan((0, 0, 0), [boat], t=10.0)
    assert r[beam(EXACT, math.atan2(10, 10))] == pytest.approx(math.hypot(10, 10) - 2, abs=0.1)


def test_the_shore_is_where_the_seabed_reaches_the_draft():
    # depth 1 m at the origin, 0.05 m shoaler per m South: 0.3 m (the draft) at -14 m
    seabed = ShelfSeabed(ShelfParams(depth0=1.0, slope_north=0.05, relief_amplitude=0.0))
    shore = ShoreMap(seabed, draft=0.3)
    r = Lidar(EXACT).scan((0, 0, 0), [], shore=shore)
    assert r[beam(EXACT, -math.pi / 2)] == pytest.approx(14.0, abs=0.5)
    assert np.isinf(r[beam(EXACT, math.pi / 2)])  # deeper to the North
    # a deep shelf has no shore within range: the march is skipped
    deep = ShoreMap(ShelfSeabed(ShelfParams(depth0=6.0, relief_amplitude=0.0)), 0.3)
    assert not deep.any_within(0.0, 0.0, 30.0)
    assert np.all(np.isinf(cast(0.0, 0.0, np.linspace(0, 6, 50), [], 0.0, 30.0, deep)))


def test_noise_dropouts_and_spurious_returns_at_their_rates():
    p = LidarParams(noise=0.05, dropout_rate=0.05, spurious_rate=0.01)
    lidar = Lidar(p, rng=np.random.default_rng(3))
    wall = Polygon(((-20, -20), (20, -20), (20, 20), (-20, 20)))
    truth = Lidar(EXACT).scan((0, 0, 0), [wall])
    scans = np.array([lidar.scan((0, 0, 0), [wall]) for _ in range(200)])
    dropped = np.isinf(scans).mean()
    assert dropped == pytest.approx(p.dropout_rate, abs=0.01)
    err = (scans - truth)[np.isfinite(scans)]
    spurious = (err < -0.5).mean()
    assert spurious == pytest.approx(p.spurious_rate, rel=0.5)
    good = err[np.abs(err) < 0.5]
    assert good.std() == pytest.approx(p.noise, rel=0.1)
    again = Lidar(p, rng=np.random.default_rng(3)).scan((0, 0, 0), [wall])
    assert np.array_equal(again, scans[0], equal_nan=True)  # seeded


def test_inside_the_minimum_range_is_minus_inf():
    r = Lidar(EXACT).scan((0, 0, 0), [Circle(0.2, 0.0, 0.1)])
    assert r[beam(EXACT, 0.0)] == -np.inf


def test_ultrasonic_cone_and_range_on_the_ring_of_the_sim_config():
    mounts = parse_mounts(SimConfig().ultrasonic_mounts)
    assert len(mounts) == 8 and mounts[0][2] == 0.0
    assert mounts[2][1] < 0  # index 2: the starboard beam (clockwise from the bow)
    p = UltrasonicParams(noise=0.0, dropout_rate=0.0)
    ring = UltrasonicRing(p, mounts)
    bow = mounts[0][0]
    # 3 m ahead of the bow and 0.6 m to the side: inside the 30 deg cone of sensor 0 only
    r = ring.ranges((0, 0, 0), [Circle(bow + 3.0, 0.6, 0.3)])
    assert 2.4 < r[0] < 3.0 and np.all(np.isinf(r[1:]))
    # 2 m to the side of the bow sensor's axis: outside its cone
    assert np.isinf(ring.ranges((0, 0, 0), [Circle(bow + 3.0, 2.0, 0.3)])[0])
    assert np.all(np.isinf(ring.ranges((0, 0, 0), [Circle(bow + 6.0, 0.0, 0.3)])))  # > 5 m


def test_bad_sensor_settings_are_refused():
    with pytest.raises(ValueError, match="range_min"):
        Lidar(LidarParams(range_min=40.0))
    with pytest.raises(ValueError, match="yaw_deg"):
        SimConfig(ultrasonic_mounts="[[1, 0, 0]]").validate()
    with pytest.raises(ValueError, match="lidar_mount"):
        SimConfig(lidar_mount=[0.0, 0.0]).validate()


def test_the_world_of_the_obstacle_file_by_path_or_by_name(tmp_path):
    assert make_world(SimConfig(), ShelfSeabed()) is None  # no file: no obstacle sensors
    demo = make_world(SimConfig(obstacles_file="obstacles_demo.yaml"), ShelfSeabed())
    assert {o.name for o in demo.obstacles} >= {"buoy", "pier"}
    assert demo.lidar_frame == "lidar_link" and len(demo.ring.mounts) == 8
    assert demo.ring_frames[7] == "ultrasonic_7_link" and demo.shore.draft == 0.3
    f = tmp_path / "one.yaml"
    f.write_text("obstacles:\n  - {circle: [5.0, 0.0, 1.0]}\n")
    w = make_world(SimConfig(obstacles_file=str(f)), ShelfSeabed())
    r = w.lidar.scan((0.0, 0.0, 0.0), w.obstacles, 0.0, w.shore)
    ahead = r[beam(w.lidar.params, 0.0) + np.arange(-2, 3)]  # a dropout may hide one beam
    assert np.median(ahead[np.isfinite(ahead)]) == pytest.approx(3.5, abs=0.2)  # mount x 0.5
