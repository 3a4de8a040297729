"""The tracker on simulated scans: buoys, a pier, a crossing vessel, ultrasonic echoes,
track confirmation and deletion, no false tracks from noise and dropouts (pure, fast)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_common.obstacles import Circle, Polygon, pack_tracks, unpack_tracks
from morvarid_obstacles.pipeline import ObstaclePipeline
from morvarid_obstacles.tracker import (
    Tracker,
    TrackerConfig,
    cluster,
    explained_echoes,
    measurements,
    scan_points,
)
from morvarid_sim.obstacle_sensors import Lidar, LidarParams, UltrasonicParams, UltrasonicRing

MOUNT = (0.5, 0.0, 0.0)
P = LidarParams()


def run(obstacles, seconds=20.0, speed=1.5, seed=1, cfg=None, ring=None, y=0.0):
    """Drive East at ``speed`` past ``obstacles``; the pose the tracker gets has EKF-like
    errors (0.2 m, 0.3 deg). Returns the pipeline and the tracks after each scan."""
    rng = np.random.default_rng([seed, 99])
    lidar = Lidar(P, MOUNT, np.random.default_rng(seed))
    pipe = ObstaclePipeline(cfg or TrackerConfig(), MOUNT, ring.mounts if ring else ())
    out = []
    for k in range(int(seconds * P.rate)):
        t = k / P.rate
        pose = (speed * t, y, 0.0)
        r = lidar.scan(pose, obstacles, t)
        est = pose + rng.normal(0, [0.2, 0.2, math.radians(0.3)])
        pipe.odometry(t, *est, speed, 0.0, 0.0)
        if ring is not None:
            for i, v in enumerate(ring.ranges(pose, obstacles, t)):
                pipe.ultrasonic(i, t, float(v))
        out.append(pipe.scan(t, r, P.angle_min, P.angle_increment, P.range_min, P.range_max))
    return pipe, out


def test_a_buoy_gives_one_confirmed_track_that_keeps_its_id():
    buoy = Circle(25.0, 3.0, 1.0)
    pipe, out = run([buoy])
    seen = [tr for tracks in out for tr in tracks]
    assert {tr.id for tr in seen} == {seen[0].id}  # one track, never lost while in range
    last = out[-1][0]
    # the circle covers the side seen: its centre is nearer than the buoy's, not beyond
    assert math.hypot(last.x - buoy.x, last.y - buoy.y) < 1.0
    assert 0.6 < last.radius < 1.5
    assert math.hypot(last.vx, last.vy) < 0.3  # at rest
    assert last.age == pytest.approx(19.9 - 0.1 * (len(out) - len(seen) - 1), abs=0.5)


def test_a_track_is_confirmed_after_n_hits_and_deleted_after_m_misses():
    cfg = TrackerConfig(confirm_hits=3, delete_misses=4)
    tr = Tracker(cfg)
    z = np.array([[10.0, 0.0, 0.5]])
    for k in range(3):
        tr.update(0.1 * k, z)
        assert len(tr.tracks()) == (1 if k == 2 else 0)
    for k in range(3, 3 + 4):
        tr.update(0.1 * k, np.zeros((0, 3)))
        assert len(tr.tracks()) == 1
    tr.update(0.8, np.zeros((0, 3)))
    assert tr.tracks() == [] and tr.counts.deleted == 1


def test_a_crossing_vessel_is_tracked_with_its_velocity():
    vessel = Circle(30.0, -25.0, 2.5, vx=0.0, vy=1.5)
    _, out = run([vessel], seconds=25.0, speed=1.0)
    tracks = out[int(20 * P.rate)]
    near = [t for t in tracks if math.hypot(t.x - 30.0, t.y - (-25.0 + 1.5 * 20)) < 4.0]
    assert len(near) == 1
    assert near[0].vy == pytest.approx(1.5, abs=0.35) and abs(near[0].vx) < 0.35


def test_a_pier_is_covered_by_circles_no_wider_than_max_radius():
    pier = Polygon(((40.0, 5.0), (70.0, 5.0), (70.0, 10.0), (40.0, 10.0)))
    cfg = TrackerConfig()
    _, out = run([pier], seconds=30.0, cfg=cfg)
    tracks = out[-1]
    assert len(tracks) >= 3 and all(t.radius <= 2 * cfg.max_radius for t in tracks)
    # the pieces of a structure are static: their centroids slide as the view changes
    assert sum(t.vx == 0.0 and t.vy == 0.0 for t in tracks) >= 3
    # the seen edge (y = 5, x 40..70 within range) lies within some track's circle
    for x in np.arange(42.0, 68.0, 2.0):
        if math.hypot(x - 45.0, 5.0) < P.range_max - 2:
            assert min(math.hypot(t.x - x, t.y - 5.0) - t.radius for t in tracks) < 1.0


def test_no_false_tracks_from_noise_spurious_returns_and_dropouts():
    noisy = LidarParams(noise=0.05, dropout_rate=0.05, spurious_rate=0.005)
    for seed in range(5):
        lidar = Lidar(noisy, MOUNT, np.random.default_rng(seed))
        pipe = ObstaclePipeline(TrackerConfig(), MOUNT)
        for k in range(300):
            t = 0.1 * k
            pipe.odometry(t, 1.5 * t, 0.0, 0.0, 1.5, 0.0, 0.0)
            tracks = pipe.scan(t, lidar.scan((1.5 * t, 0.0, 0.0), [], t), noisy.angle_min,
                               noisy.angle_increment, noisy.range_min, noisy.range_max)  # fmt: skip
            assert tracks == []
        assert pipe.tracker.counts.confirmed == 0


def test_an_ultrasonic_echo_alone_makes_a_track():
    ring = UltrasonicRing(UltrasonicParams(), [(1.5, 0.0, 0.0), (0.0, -1.0, -math.pi / 2)])
    post = Circle(0.3, -3.5, 0.3)  # beside the boat, below the lidar's view: not in the scan
    cfg = TrackerConfig()
    pipe = ObstaclePipeline(cfg, MOUNT, ring.mounts)
    lidar = Lidar(P, MOUNT)
    for k in range(10):
        t = 0.1 * k
        pipe.odometry(t, 0.0, 0.0, 0.0)
        for i, v in enumerate(ring.ranges((0, 0, 0), [post], t)):
            pipe.ultrasonic(i, t, float(v))
        tracks = pipe.scan(t, lidar.scan((0, 0, 0), [], t), P.angle_min, P.angle_increment,
                           P.range_min, P.range_max)  # fmt: skip
    assert len(tracks) == 1 and math.hypot(tracks[0].x - 0.3, tracks[0].y + 3.5) < 0.6


def test_echoes_the_lidar_explains_make_no_second_track():
    # a buoy 30 deg off the beam sensor's axis: its echo, put on the axis, lies 2.4 m
    # from the buoy; the lidar sees the buoy, so the echo is its and no track is made
    ring = UltrasonicRing(UltrasonicParams(), [(0.0, -1.0, -math.pi / 2)])
    buoy = Circle(2.0, -4.2, 0.5)
    cfg = TrackerConfig(ultrasonic_fov_deg=70.0)
    pipe = ObstaclePipeline(cfg, MOUNT, ring.mounts)
    lidar = Lidar(P, MOUNT)
    for k in range(10):
        t = 0.1 * k
        pipe.odometry(t, 0.0, 0.0, 0.0)
        pipe.ultrasonic(0, t, 3.27, math.radians(70.0))  # the range to the buoy's edge
        tracks = pipe.scan(t, lidar.scan((0, 0, 0), [buoy], t), P.angle_min,
                           P.angle_increment, P.range_min, P.range_max)  # fmt: skip
    assert len(tracks) == 1 and math.hypot(tracks[0].x - 2.0, tracks[0].y + 4.2) < 0.6
    assert pipe.counts["echoes_explained"] == 10 and pipe.counts["echoes_used"] == 0
    # without the lidar's view the same echo is used (the ring is the near backup)
    assert not explained_echoes([3.27], [(0.0, -1.0, -math.pi / 2)], [math.radians(70.0)],
                                (0.0, 0.0, 0.0), np.zeros((0, 2)), [], 0.5)[0]  # fmt: skip


def test_bad_input_is_counted_not_raised():
    pipe = ObstaclePipeline(TrackerConfig(), MOUNT, [(0, 0, 0)])
    r = np.full(360, np.inf)
    assert pipe.scan(0.0, r, P.angle_min, P.angle_increment, 0.3, 30.0) is None  # no pose
    pipe.odometry(0.0, 0.0, 0.0, 0.0)
    assert pipe.scan(0.0, [], P.angle_min, P.angle_increment, 0.3, 30.0) is None
    assert pipe.scan(math.nan, r, P.angle_min, P.angle_increment, 0.3, 30.0) is None
    assert pipe.scan(0.0, r, P.angle_min, 0.0, 0.3, 30.0) is None
    pipe.ultrasonic(5, 0.0, 1.0)
    pipe.ultrasonic(0, 0.0, math.nan)
    assert pipe.scan(0.1, r, P.angle_min, P.angle_increment, 0.3, 30.0) == []
    assert pipe.scan(0.05, r, P.angle_min, P.angle_increment, 0.3, 30.0) == []  # older
    level, _, v = pipe.status(now=0.2, started=0.0)
    assert pipe.status(now=5.0, started=0.0)[0] == 1  # no scan for 4.9 s: WARN
    fresh = ObstaclePipeline(TrackerConfig(), MOUNT)
    assert fresh.status(1.0, 0.0)[0] == 0 and fresh.status(4.0, 0.0)[0] == 1
    assert v["scans_skipped_no_pose"] == 1 and v["bad_scans"] == 3 and v["bad_ranges"] == 2
    assert v["out_of_order_scans"] == 1 and v["scans"] == 1 and level == 0
    with pytest.raises(ValueError, match="min_points"):
        TrackerConfig(min_points=0).validate()


def test_clusters_and_the_published_layout():
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0], [5.2, 5.1], [20.0, 0.0]])
    n, labels = cluster(pts, 1.0)
    assert n == 3 and labels[0] == labels[1] != labels[2] == labels[3] != labels[4]
    z = measurements(pts, labels, n, np.zeros(5, dtype=bool), TrackerConfig())
    assert len(z) == 2  # the lone point is not a cluster
    _, out = run([Circle(20.0, 0.0, 1.0)], seconds=2.0)
    back = unpack_tracks(pack_tracks(out[-1]))
    assert [(t.id, round(t.x, 3)) for t in back] == [(t.id, round(t.x, 3)) for t in out[-1]]


def test_returns_from_the_boat_itself_are_left_out():
    # a return 0.8 m ahead of the lidar (on the bow) and one 5 m ahead
    r = np.full(P.beams, np.inf)
    ahead = int(np.argmin(np.abs(P.angles())))
    r[ahead], r[ahead + 1] = 0.8, 5.0
    box = TrackerConfig().self_box
    pts, beams, _ = scan_points(r, P.angle_min, P.angle_increment, P.range_min, P.range_max,
                                (10.0, 0.0, 0.0), MOUNT, box)  # fmt: skip
    assert beams.tolist() == [ahead + 1] and pts[0, 0] == pytest.approx(15.5, abs=0.1)
    assert len(scan_points(r, P.angle_min, P.angle_increment, P.range_min, P.range_max,
                           (10.0, 0.0, 0.0), MOUNT)[0]) == 2  # fmt: skip
