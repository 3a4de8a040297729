"""Scans and ranges into tracked obstacles in ``map`` (pure; no rclpy).

``scan_points`` / ``range_points`` put a LaserScan's and the ultrasonic ring's returns
into ``map`` with the boat's pose and the sensors' mounts; ``cluster`` joins points
closer than ``eps`` (scipy ``cKDTree.query_pairs`` + connected components);
``measurements`` turns each cluster into circles (centre, radius), splitting long ones
(a pier, the shore) on a map-fixed grid; ``Tracker.update`` associates them with the
tracks (Hungarian, ``linear_sum_assignment``, gated) and runs a constant-velocity Kalman
filter per track; a track is confirmed after ``confirm_hits`` hits and deleted after
``delete_misses`` misses. Reasoning and numbers: docs/design/obstacles.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_common.config import param
from morvarid_common.obstacles import Track
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class TrackerConfig:
    vessel_file: str = param("", "vessel file with the sensor mounts ('' = the simulated boat's)")
    cluster_eps: float = param(1.0, "points closer than this join one cluster, m")
    breakpoint_lambda_deg: float = param(
        10.0,
        "neighbouring beams join when nearer than the adaptive breakpoint of a surface "
        "seen at this grazing angle (Borges and Aldon 2004), deg",
    )
    range_sigma: float = param(0.05, "the lidar's range noise in the breakpoint, m")
    self_box: list[float] = param(
        [-1.6, 1.6, -1.1, 1.1],
        "[x_min, x_max, y_min, y_max] in base_link: lidar returns inside are the boat's own "
        "(hull, mast, spray at the bow), not obstacles",
    )
    min_points: int = param(2, "lidar points a cluster needs (an ultrasonic echo alone counts)")
    max_radius: float = param(
        4.0, "wider clusters (a pier, the shore) are cut into circles of at most this, m"
    )
    min_radius: float = param(0.25, "smallest extent radius given to a track, m")
    gate: float = param(2.5, "association gate beyond the two radii, m")
    confirm_hits: int = param(3, "hits before a track is confirmed (published)")
    delete_misses: int = param(10, "consecutive misses that delete a confirmed track")
    tentative_misses: int = param(2, "consecutive misses that delete a tentative track")
    accel_sigma: float = param(0.5, "constant-velocity model's white acceleration, m/s^2")
    meas_sigma: float = param(0.4, "a cluster centre's 1-sigma error (pose + sensor), m")
    ultrasonic_max_age: float = param(
        0.3, "ultrasonic ranges older than this at a scan are dropped, s"
    )
    ultrasonic_fov_deg: float = param(
        30.0, "the ring's cone, full angle, deg, where a Range gives no field_of_view"
    )
    echo_tol: float = param(
        0.5, "an echo this near in range to a lidar return or a track in its cone is theirs, m"
    )
    pose_max_age: float = param(0.5, "no pose within this of a scan: the scan is skipped, s")

    def validate(self) -> None:
        if not 0 < self.breakpoint_lambda_deg < 90 or self.range_sigma < 0:
            raise ValueError("breakpoint_lambda_deg must be in (0, 90), range_sigma >= 0")
        for name in ("cluster_eps", "max_radius", "gate", "meas_sigma", "pose_max_age"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        if self.min_points < 1 or self.confirm_hits < 1 or self.delete_misses < 1:
            raise ValueError("min_points, confirm_hits and delete_misses must be >= 1")
        if len(self.self_box) != 4:
            raise ValueError(f"self_box must be [x_min, x_max, y_min, y_max], got {self.self_box}")
        if self.tentative_misses < 1 or self.min_radius < 0 or self.accel_sigma < 0:
            raise ValueError("tentative_misses >= 1, min_radius and accel_sigma >= 0")


def _to_map(pose, mount, r, a) -> np.ndarray:
    x, y, psi = pose
    mx, my, myaw = mount
    c, s = math.cos(psi), math.sin(psi)
    ox, oy = x + c * mx - s * my, y + s * mx + c * my
    th = psi + myaw + a
    return np.column_stack((ox + r * np.cos(th), oy + r * np.sin(th)))


def scan_points(ranges, angle_min, angle_increment, range_min, range_max, pose, mount,
                self_box=None):  # fmt: skip
    """(N, 2) map points of a scan's valid returns (finite, within [range_min, range_max],
    outside ``self_box`` in base_link), (N,) their beam indices and (N,) ranges."""
    r = np.asarray(ranges, dtype=float)
    a = angle_min + angle_increment * np.arange(len(r))
    ok = np.isfinite(r) & (r >= range_min) & (r <= range_max)
    if self_box is not None:
        x0, x1, y0, y1 = self_box
        with np.errstate(invalid="ignore"):
            bx = mount[0] + r * np.cos(mount[2] + a)
            by = mount[1] + r * np.sin(mount[2] + a)
        ok &= ~((bx >= x0) & (bx <= x1) & (by >= y0) & (by <= y1))
    return _to_map(pose, mount, r[ok], a[ok]), np.flatnonzero(ok), r[ok]


def scan_links(points, beams, ranges, angle_increment, cfg) -> np.ndarray:
    """(K, 2) pairs of successive returns (one missing beam allowed) on one surface.

    The adaptive breakpoint: two returns ``n`` beams apart (angle ``n dphi``) are linked
    when ``|p_i - p_j| <= r_i sin(n dphi) / sin(lambda - n dphi) + 3 sigma``, so a wall
    seen at a grazing angle down to ``lambda`` stays one cluster however far it is.
    """
    if len(beams) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    gap = np.diff(beams)
    lam = math.radians(cfg.breakpoint_lambda_deg)
    phi = np.abs(gap * angle_increment)
    ok = (gap <= 2) & (phi < lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        dmax = ranges[:-1] * np.sin(phi) / np.sin(lam - phi) + 3 * cfg.range_sigma
    d = np.hypot(*(points[1:] - points[:-1]).T)
    i = np.flatnonzero(ok & (d <= dmax))
    return np.column_stack((i, i + 1))


def range_points(ranges, mounts, pose, range_min=0.0, range_max=math.inf) -> np.ndarray:
    """(N, 2) map points of the ultrasonic echoes, each on its sensor's axis."""
    out = [
        _to_map(pose, m, np.array([r]), np.zeros(1))
        for r, m in zip(ranges, mounts, strict=True)
        if math.isfinite(r) and range_min <= r <= range_max
    ]
    return np.concatenate(out) if out else np.zeros((0, 2))


def explained_echoes(ranges, mounts, fovs, pose, points, circles, tol) -> np.ndarray:
    """Mask of the echoes that a lidar point or a track (``circles``: (x, y, radius))
    explains: something in the echo's cone at its range, within ``tol``. An echo is put
    on its sensor's axis, up to r tan(fov / 2) beside what it hit; only the echoes the
    lidar does not explain are kept (docs/design/obstacles.md, "Tracking")."""
    r = np.asarray(ranges, dtype=float)[:, None]
    m = np.asarray(mounts, dtype=float).reshape(-1, 3)
    half = 0.5 * np.asarray(fovs, dtype=float)[:, None]
    x, y, psi = pose
    c, s = math.cos(psi), math.sin(psi)
    sx = (x + c * m[:, 0] - s * m[:, 1])[:, None]  # each sensor in map, (E, 1)
    sy = (y + s * m[:, 0] + c * m[:, 1])[:, None]
    th = (psi + m[:, 2])[:, None]
    out = np.zeros(len(m), dtype=bool)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts):
        dx, dy = pts[None, :, 0] - sx, pts[None, :, 1] - sy  # (E, N)
        off = np.abs(wrap_pi(np.arctan2(dy, dx) - th))
        out |= ((np.abs(np.hypot(dx, dy) - r) <= tol) & (off <= half)).any(axis=1)
    cir = np.asarray(circles, dtype=float).reshape(-1, 3)
    if len(cir):
        dx, dy = cir[None, :, 0] - sx, cir[None, :, 1] - sy
        dc = np.maximum(np.hypot(dx, dy), 1e-6)
        off = np.abs(wrap_pi(np.arctan2(dy, dx) - th))
        wide = half + np.arcsin(np.clip(cir[None, :, 2] / dc, 0.0, 1.0))
        out |= ((np.abs(dc - cir[None, :, 2] - r) <= tol) & (off <= wide)).any(axis=1)
    return out


def cluster(points: np.ndarray, eps: float, links=None) -> tuple[int, np.ndarray]:
    """(n clusters, label per point): points within ``eps`` and the ``links`` pairs are
    joined (single linkage: the connected components)."""
    n = len(points)
    if n == 0:
        return 0, np.zeros(0, dtype=int)
    pairs = cKDTree(points).query_pairs(eps, output_type="ndarray")
    if links is not None and len(links):
        pairs = np.concatenate([pairs.reshape(-1, 2), links])
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)


def measurements(points, labels, n, strong, cfg: TrackerConfig) -> np.ndarray:
    """(M, 4) circles [x, y, radius, piece] of the clusters with enough points.

    ``strong`` marks points that make a cluster on their own (ultrasonic echoes). A
    cluster wider than ``max_radius`` is cut on a map-fixed grid of cell
    ``max_radius * sqrt(2)``, so a pier's or the shore's pieces are the same each scan
    (``piece`` 1: a part of a structure, tracked as static).
    """
    out = []
    cell = cfg.max_radius * math.sqrt(2.0)
    for k in range(n):
        sel = labels == k
        if sel.sum() < cfg.min_points and not strong[sel].any():
            continue
        pts = points[sel]
        c = pts.mean(axis=0)
        r = float(np.sqrt(((pts - c) ** 2).sum(axis=1).max()))
        if r <= cfg.max_radius:
            out.append((c[0], c[1], max(r, cfg.min_radius), 0.0))
            continue
        keys = np.floor(pts / cell).astype(np.int64)
        _, inv = np.unique(keys, axis=0, return_inverse=True)
        for j in range(inv.max() + 1):
            p = pts[inv.ravel() == j]
            cj = p.mean(axis=0)
            rj = float(np.sqrt(((p - cj) ** 2).sum(axis=1).max()))
            out.append((cj[0], cj[1], max(rj, cfg.min_radius), 1.0))
    return np.array(out, dtype=float).reshape(-1, 4)


@dataclass
class _Track:
    id: int
    x: np.ndarray  # [x, y, vx, vy]
    P: np.ndarray
    radius: float
    t0: float
    hits: int = 1
    misses: int = 0
    confirmed: bool = False
    static: bool = False  # a piece of a structure: no velocity (see Tracker.update)


@dataclass
class TrackerCounts:
    scans: int = 0
    points: int = 0
    clusters: int = 0
    created: int = 0
    confirmed: int = 0
    deleted: int = 0
    out_of_order: int = 0
    last_cost_ms: float = 0.0
    max_cost_ms: float = 0.0
    cost_s: float = 0.0
    extra: dict = field(default_factory=dict)


class Tracker:
    """Circles per scan -> tracks (``update``); ``tracks()`` the confirmed ones."""

    def __init__(self, cfg: TrackerConfig = TrackerConfig()):
        cfg.validate()
        self.cfg = cfg
        self._tracks: list[_Track] = []
        self._next_id = 1
        self._t: float | None = None
        self.counts = TrackerCounts()

    def process(self, t: float, points: np.ndarray, strong=None, links=None):
        """One scan's map points (which are ultrasonic echoes, which pairs are one
        surface: ``scan_links``) -> confirmed tracks."""
        t_start = time.perf_counter()
        if self._t is not None and t <= self._t:
            self.counts.out_of_order += 1
            return self.tracks(self._t)
        strong = np.zeros(len(points), dtype=bool) if strong is None else np.asarray(strong)
        n, labels = cluster(points, self.cfg.cluster_eps, links)
        z = measurements(points, labels, n, strong, self.cfg)
        self.update(t, z)
        c = self.counts
        c.scans += 1
        c.points += len(points)
        c.clusters += len(z)
        cost = time.perf_counter() - t_start
        c.last_cost_ms = 1e3 * cost
        c.max_cost_ms = max(c.max_cost_ms, c.last_cost_ms)
        c.cost_s += cost
        return self.tracks(t)

    def _predict(self, dt: float) -> None:
        q = self.cfg.accel_sigma**2
        F = np.eye(4)
        F[0, 2] = F[1, 3] = dt
        g = np.array([[dt * dt / 2, 0], [0, dt * dt / 2], [dt, 0], [0, dt]])
        Q = q * g @ g.T
        for tr in self._tracks:
            tr.x = F @ tr.x
            tr.P = F @ tr.P @ F.T + Q

    def update(self, t: float, z: np.ndarray) -> None:
        """Predict to ``t``, associate the circles ``z`` (M, 3 or 4: ``measurements``),
        correct, create, delete. A piece of a structure (a pier, the shore) moves its
        track halfway to it and sets no velocity: the pieces' centroids slide as the
        boat's view of the structure changes, which the filter would take for motion."""
        cfg = self.cfg
        piece = z[:, 3] > 0 if z.shape[1] > 3 else np.zeros(len(z), dtype=bool)
        p0 = np.diag([cfg.meas_sigma**2, cfg.meas_sigma**2, 1.0, 1.0])
        if self._t is not None:
            self._predict(t - self._t)
        self._t = t
        tracks = self._tracks
        matched_t, matched_z = np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        if tracks and len(z):
            pos = np.array([tr.x[:2] for tr in tracks])
            rad = np.array([tr.radius for tr in tracks])
            d = np.hypot(pos[:, None, 0] - z[None, :, 0], pos[:, None, 1] - z[None, :, 1])
            ok = d <= cfg.gate + rad[:, None] + z[None, :, 2]
            big = 1e6
            rows, cols = linear_sum_assignment(np.where(ok, d, big))
            keep = ok[rows, cols]
            matched_t, matched_z = rows[keep], cols[keep]
        R = np.eye(2) * cfg.meas_sigma**2
        for i, j in zip(matched_t.tolist(), matched_z.tolist(), strict=True):
            tr = tracks[i]
            if piece[j]:
                c = 0.5 * (tr.x[:2] + z[j, :2])
                tr.x, tr.P, tr.static = np.r_[c, 0.0, 0.0], p0.copy(), True
                tr.radius = float(np.hypot(*(c - z[j, :2]))) + float(z[j, 2])
            else:
                if tr.static:  # no longer a piece: its velocity starts from zero again
                    tr.P, tr.static = p0.copy(), False
                S = tr.P[:2, :2] + R
                K = tr.P[:, :2] @ np.linalg.inv(S)
                tr.x = tr.x + K @ (z[j, :2] - tr.x[:2])
                tr.P = tr.P - K @ tr.P[:2, :]
                tr.radius = max(float(z[j, 2]), 0.8 * tr.radius + 0.2 * float(z[j, 2]))
            tr.hits += 1
            tr.misses = 0
            if not tr.confirmed and tr.hits >= cfg.confirm_hits:
                tr.confirmed = True
                self.counts.confirmed += 1
        hit = np.zeros(len(tracks), dtype=bool)
        hit[matched_t] = True
        for i in np.flatnonzero(~hit).tolist():
            tracks[i].misses += 1
        keep = [
            tr
            for tr in tracks
            if tr.misses <= (cfg.delete_misses if tr.confirmed else cfg.tentative_misses)
        ]
        self.counts.deleted += len(tracks) - len(keep)
        used = np.zeros(len(z), dtype=bool)
        used[matched_z] = True
        for j in np.flatnonzero(~used).tolist():
            x = np.array([z[j, 0], z[j, 1], 0.0, 0.0])
            keep.append(_Track(self._next_id, x, p0.copy(), float(z[j, 2]), t,
                               static=bool(piece[j])))  # fmt: skip
            self._next_id += 1
            self.counts.created += 1
        if cfg.confirm_hits <= 1:
            for tr in keep:
                if not tr.confirmed:
                    tr.confirmed = True
                    self.counts.confirmed += 1
        self._tracks = keep

    def tracks(self, t: float | None = None) -> list[Track]:
        """The confirmed tracks (``morvarid_common.obstacles.Track``), age at ``t``."""
        t = self._t if t is None else t
        return [
            Track(
                float(tr.x[0]),
                float(tr.x[1]),
                tr.radius,
                float(tr.x[2]),
                float(tr.x[3]),
                float(t - tr.t0),
                tr.id,
            )  # fmt: skip
            for tr in self._tracks
            if tr.confirmed
        ]

    def circles(self) -> list[tuple[float, float, float]]:
        """(x, y, radius) of each confirmed track, without building ``Track`` objects."""
        return [(float(tr.x[0]), float(tr.x[1]), tr.radius) for tr in self._tracks if tr.confirmed]

    @property
    def n_confirmed(self) -> int:
        return sum(1 for tr in self._tracks if tr.confirmed)

    @property
    def last_time(self) -> float | None:
        """Stamp of the last scan tracked (None before the first)."""
        return self._t

    @property
    def tentative(self) -> int:
        return sum(1 for tr in self._tracks if not tr.confirmed)
