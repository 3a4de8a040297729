"""obstacle_node's pure layer: the pose, the ultrasonic echoes and each scan in order.

``ObstaclePipeline.odometry`` keeps the newest EKF pose (map, with its velocity and yaw
rate); ``ultrasonic`` keeps each sensor's newest echo; ``scan`` puts the scan and the
fresh echoes into ``map`` with the pose carried to the scan's stamp (constant velocity
over at most ``pose_max_age``), runs the ``Tracker`` and returns the confirmed tracks,
or None for a scan it had to skip (no pose, bad message: counted, never raised).
"""

from __future__ import annotations

import math

import numpy as np

from .tracker import (
    Tracker,
    TrackerConfig,
    explained_echoes,
    range_points,
    scan_links,
    scan_points,
)


class ObstaclePipeline:
    def __init__(self, cfg: TrackerConfig, lidar_mount, ultrasonic_mounts=()):
        self.cfg = cfg
        self.tracker = Tracker(cfg)
        self.lidar_mount = tuple(lidar_mount)
        self.us_mounts = [tuple(m) for m in ultrasonic_mounts]
        fov = math.radians(cfg.ultrasonic_fov_deg)
        self._us = [(-math.inf, math.inf, fov)] * len(self.us_mounts)  # (stamp, range, fov)
        self._pose: tuple | None = None  # (t, x, y, yaw, vx, vy, r)
        self.counts = {"scans_skipped_no_pose": 0, "bad_scans": 0, "bad_ranges": 0,
                       "echoes_used": 0, "echoes_explained": 0}  # fmt: skip

    def odometry(self, t, x, y, yaw, vx_map=0.0, vy_map=0.0, yaw_rate=0.0) -> None:
        vals = (t, x, y, yaw, vx_map, vy_map, yaw_rate)
        if all(math.isfinite(v) for v in vals):
            self._pose = vals

    def pose_at(self, t: float):
        """(x, y, yaw) at ``t`` from the newest pose, or None if none within pose_max_age."""
        if self._pose is None:
            return None
        t0, x, y, yaw, vx, vy, r = self._pose
        dt = t - t0
        if abs(dt) > self.cfg.pose_max_age:
            return None
        return x + vx * dt, y + vy * dt, yaw + r * dt

    def ultrasonic(self, index: int, t: float, rng: float, fov: float = 0.0) -> None:
        """One echo; ``fov`` its cone (Range.field_of_view, rad; 0: the configured)."""
        if not (0 <= index < len(self._us)) or math.isnan(rng) or not math.isfinite(t):
            self.counts["bad_ranges"] += 1
            return
        ok = math.isfinite(fov) and 0.0 < fov < math.pi
        self._us[index] = (t, rng, fov if ok else math.radians(self.cfg.ultrasonic_fov_deg))

    def scan(self, t, ranges, angle_min, angle_increment, range_min, range_max):
        """One LaserScan -> confirmed tracks (list of ``Track``) or None if skipped."""
        ok = all(map(math.isfinite, (t, angle_min, angle_increment, range_min)))
        if not (ok and angle_increment != 0 and len(ranges) > 0 and range_max > range_min):
            self.counts["bad_scans"] += 1
            return None
        pose = self.pose_at(t)
        if pose is None:
            self.counts["scans_skipped_no_pose"] += 1
            return None
        pts, beams, r = scan_points(ranges, angle_min, angle_increment, range_min, range_max,
                                    pose, self.lidar_mount, self.cfg.self_box)  # fmt: skip
        links = scan_links(pts, beams, r, angle_increment, self.cfg)
        fresh = [
            (r, m, fov)
            for (ts, r, fov), m in zip(self._us, self.us_mounts, strict=True)
            if abs(t - ts) <= self.cfg.ultrasonic_max_age and math.isfinite(r)
        ]
        if fresh:
            known = self.tracker.circles()
            rs, ms, fovs = ([f[k] for f in fresh] for k in range(3))
            mine = explained_echoes(rs, ms, fovs, pose, pts, known, self.cfg.echo_tol)
            self.counts["echoes_explained"] += int(mine.sum())
            fresh = [f for f, e in zip(fresh, mine, strict=True) if not e]
            self.counts["echoes_used"] += len(fresh)
        if fresh:
            us = range_points([f[0] for f in fresh], [f[1] for f in fresh], pose)
            strong = np.r_[np.zeros(len(pts), dtype=bool), np.ones(len(us), dtype=bool)]
            pts = np.concatenate([pts, us])
        else:
            strong = None
        return self.tracker.process(t, pts, strong, links)

    def status(self, now: float, started: float, stale_after: float = 3.0):
        """(level, message, values) for diagnostics at time ``now`` (the scans' clock):
        WARN when no scan was tracked within ``stale_after`` s (after as long a start)."""
        c = self.tracker.counts
        n = self.tracker.n_confirmed
        values = {
            "tracks": n,
            "tentative": self.tracker.tentative,
            "scans": c.scans,
            **self.counts,
            "points": c.points,
            "clusters": c.clusters,
            "tracks_created": c.created,
            "tracks_confirmed": c.confirmed,
            "tracks_deleted": c.deleted,
            "out_of_order_scans": c.out_of_order,
            "cost_ms_mean": f"{1e3 * c.cost_s / c.scans:.3f}" if c.scans else "0",
            "cost_ms_max": f"{c.max_cost_ms:.3f}",
        }
        last = self.tracker.last_time
        if last is None:
            if now - started <= stale_after:
                return 0, "waiting for the first lidar scan", values
            return 1, "no scan tracked (lidar/scan with odometry/filtered)", values
        if now - last > stale_after:
            return 1, f"no scan tracked for {now - last:.1f} s", values
        return 0, f"tracking {n} obstacles", values
