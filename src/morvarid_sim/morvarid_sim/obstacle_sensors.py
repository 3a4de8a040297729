"""The simulated obstacle sensors: a 2-D lidar and an ultrasonic ring (pure numpy, seeded).

``cast`` is the ray caster: the first hit of each ray on the circles (quadratic), the
polygons' edges (segment intersection) and the shore, where the seabed is at or above
the draft (a ray march on a cached boolean grid, ``ShoreMap``). ``Lidar.scan`` and
``UltrasonicRing.ranges`` add the sensors' errors: Gaussian range noise, dropouts
(+inf: no return), spurious returns (spray, birds) and REP 117's -inf below the minimum
range. SIMULATED data. Reasoning and numbers: docs/design/obstacles.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from morvarid_common.obstacles import Circle, Polygon


@dataclass(frozen=True)
class LidarParams:
    rate: float = 10.0  # scans per second
    beams: int = 360  # over 360 deg, the first at -180 deg (behind), CCW
    range_min: float = 0.3  # m
    range_max: float = 30.0  # m
    noise: float = 0.03  # range noise, 1 sigma, m
    dropout_rate: float = 0.02  # share of beams with no return
    spurious_rate: float = 0.002  # share of beams with a return at a random range

    def validate(self) -> None:
        if not (self.rate > 0 and self.beams >= 4 and 0 <= self.range_min < self.range_max):
            raise ValueError("lidar: need rate > 0, beams >= 4, 0 <= range_min < range_max")
        for name in ("noise", "dropout_rate", "spurious_rate"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"lidar {name} must be >= 0")

    @property
    def angle_min(self) -> float:
        return -math.pi

    @property
    def angle_increment(self) -> float:
        return 2.0 * math.pi / self.beams

    def angles(self) -> np.ndarray:
        """Beam angles in the sensor frame, rad."""
        return self.angle_min + self.angle_increment * np.arange(self.beams)


@dataclass(frozen=True)
class UltrasonicParams:
    range_min: float = 0.2  # m
    range_max: float = 5.0  # m
    field_of_view_deg: float = 30.0  # full cone angle
    rays: int = 7  # rays across the cone (the nearest echo in it is the range)
    noise: float = 0.02  # m, 1 sigma
    dropout_rate: float = 0.02

    def validate(self) -> None:
        if not (0 <= self.range_min < self.range_max and 0 < self.field_of_view_deg < 180):
            raise ValueError("ultrasonic: need 0 <= range_min < range_max, 0 < fov < 180 deg")
        if self.rays < 1 or self.noise < 0 or self.dropout_rate < 0:
            raise ValueError("ultrasonic: rays >= 1, noise and dropout_rate >= 0")


class ShoreMap:
    """Where the seabed is at or above ``draft`` (land for the boat), on a cached grid.

    ``seabed.depth(east, north)`` (vectorised, m below the surface) is sampled at
    ``cell`` m in tiles of ``tile`` x ``tile`` cells, each computed once when first
    needed; ``shallow(e, n)`` looks the points up (the cell's centre decides).
    """

    def __init__(self, seabed, draft: float, cell: float = 0.5, tile: int = 128):
        self.seabed, self.draft, self.cell, self.tile = seabed, float(draft), float(cell), tile
        self._tiles: dict[tuple[int, int], np.ndarray | None] = {}
        self._patch_key: tuple | None = None
        self._patch_value: np.ndarray | None = None

    def _get(self, ti: int, tj: int) -> np.ndarray | None:
        key = (ti, tj)
        if key not in self._tiles:
            n, c = self.tile, self.cell
            e = (tj * n + np.arange(n) + 0.5) * c
            nn = (ti * n + np.arange(n) + 0.5) * c
            ee, nn = np.meshgrid(e, nn)
            m = np.asarray(self.seabed.depth(ee, nn)) <= self.draft
            self._tiles[key] = m if m.any() else None  # None: no shore in the tile
        return self._tiles[key]

    def any_within(self, east: float, north: float, radius: float) -> bool:
        """True when a tile touching the square of ``radius`` about (east, north) has shore."""
        size = self.tile * self.cell
        j0, j1 = math.floor((east - radius) / size), math.floor((east + radius) / size)
        i0, i1 = math.floor((north - radius) / size), math.floor((north + radius) / size)
        return any(
            self._get(i, j) is not None for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)
        )

    def _patch(self, i0: int, i1: int, j0: int, j1: int) -> np.ndarray | None:
        """Tiles i0..i1 x j0..j1 as one array (None when none has shore); the last is kept."""
        key = (i0, i1, j0, j1)
        if key != self._patch_key:
            tiles = [[self._get(i, j) for j in range(j0, j1 + 1)] for i in range(i0, i1 + 1)]
            if all(m is None for row in tiles for m in row):
                patch = None
            else:
                z = np.zeros((self.tile, self.tile), dtype=bool)
                patch = np.block([[z if m is None else m for m in row] for row in tiles])
            self._patch_key, self._patch_value = key, patch
        return self._patch_value

    def shallow(self, east: np.ndarray, north: np.ndarray) -> np.ndarray:
        """Boolean array: the points are on the shore."""
        ci = np.floor(np.asarray(north) / self.cell).astype(np.int64)
        cj = np.floor(np.asarray(east) / self.cell).astype(np.int64)
        n = self.tile
        i0, i1 = int(ci.min()) // n, int(ci.max()) // n
        j0, j1 = int(cj.min()) // n, int(cj.max()) // n
        patch = self._patch(i0, i1, j0, j1)
        if patch is None:
            return np.zeros(ci.shape, dtype=bool)
        return patch[ci - i0 * n, cj - j0 * n]


def _hit_circles(ox, oy, dx, dy, circles, out) -> None:
    for c in circles:
        fx, fy = ox - c.x, oy - c.y
        b = fx * dx + fy * dy
        cc = fx * fx + fy * fy - c.radius * c.radius
        disc = b * b - cc
        ok = disc >= 0
        sq = np.sqrt(np.where(ok, disc, 0.0))
        s = np.where(cc < 0, 0.0, -b - sq)  # inside: a return at once
        np.minimum(out, np.where(ok & (s >= 0), s, np.inf), out=out)


def _hit_segments(ox, oy, dx, dy, a, b, out) -> None:
    """Rays (o, d) against segments a->b: o + s d = a + u (b - a), s >= 0, 0 <= u <= 1."""
    ex, ey = (b - a)[:, 0][None, :], (b - a)[:, 1][None, :]
    wx, wy = a[:, 0][None, :] - ox[:, None], a[:, 1][None, :] - oy[:, None]
    den = dx[:, None] * ey - dy[:, None] * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (wx * ey - wy * ex) / den
        u = (wx * dy[:, None] - wy * dx[:, None]) / den
    ok = (np.abs(den) > 1e-12) & (s >= 0) & (u >= 0) & (u <= 1)
    np.minimum(out, np.min(np.where(ok, s, np.inf), axis=1), out=out)


def cast(ox, oy, angles, obstacles, t: float, range_max: float, shore=None, step=0.25):
    """True ranges (m; inf: nothing within ``range_max``) of rays from (ox, oy) at ``angles``.

    ``ox``, ``oy``, ``angles`` broadcast to one shape (map frame, rad ENU); ``obstacles``
    the ``morvarid_common.obstacles`` list, moved to time ``t``; ``shore`` a ``ShoreMap``
    or None; the shore is found by marching at ``step`` m.
    """
    ox, oy, angles = (np.ravel(v).astype(float) for v in np.broadcast_arrays(ox, oy, angles))
    dx, dy = np.cos(angles), np.sin(angles)
    out = np.full(angles.shape, np.inf)
    moved = [o.at(t) for o in obstacles]
    circles = [o for o in moved if isinstance(o, Circle)]
    if circles:
        _hit_circles(ox, oy, dx, dy, circles, out)
    polys = [np.asarray(o.points, dtype=float) for o in moved if isinstance(o, Polygon)]
    if polys:
        a = np.concatenate(polys)
        b = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
        _hit_segments(ox, oy, dx, dy, a, b, out)
    if shore is not None and shore.any_within(float(ox.mean()), float(oy.mean()), range_max):
        s = step * np.arange(0, int(math.ceil(range_max / step)) + 1)
        land = shore.shallow(ox[:, None] + dx[:, None] * s, oy[:, None] + dy[:, None] * s)
        first = np.argmax(land, axis=1)
        hit = land[np.arange(len(first)), first]
        np.minimum(out, np.where(hit, s[first], np.inf), out=out)
    out[out > range_max] = np.inf
    return out


def sensor_pose(pose, mount) -> tuple[float, float, float]:
    """Map pose (x, y, yaw) of a sensor mounted at ``mount`` = (x, y, yaw) in base_link."""
    x, y, psi = pose
    mx, my, myaw = mount
    c, s = math.cos(psi), math.sin(psi)
    return x + c * mx - s * my, y + s * mx + c * my, psi + myaw


class Lidar:
    """The simulated 2-D lidar: ``scan(pose, obstacles, t, shore)`` -> ranges (m)."""

    def __init__(self, params: LidarParams, mount=(0.0, 0.0, 0.0), rng=None):
        params.validate()
        self.params, self.mount = params, tuple(mount)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._angles = params.angles()

    def scan(self, pose, obstacles, t: float = 0.0, shore=None) -> np.ndarray:
        """One scan from the boat's ``pose`` (x, y, yaw in map): float32 ranges, REP 117."""
        p = self.params
        sx, sy, syaw = sensor_pose(pose, self.mount)
        r = cast(sx, sy, syaw + self._angles, obstacles, t, p.range_max, shore)
        rng = self.rng
        n = p.beams
        r = r + p.noise * rng.standard_normal(n)
        spur = rng.random(n) < p.spurious_rate
        r = np.where(spur, np.minimum(r, rng.uniform(p.range_min, p.range_max, n)), r)
        r[rng.random(n) < p.dropout_rate] = np.inf
        r[r < p.range_min] = -np.inf
        r[r > p.range_max] = np.inf
        return r.astype(np.float32)


class UltrasonicRing:
    """The simulated ultrasonic ring: ``ranges(pose, obstacles, t, shore)`` -> one per sensor.

    Each sensor's range is the nearest echo within its cone (``rays`` rays across the
    field of view), with noise and dropouts (+inf: nothing within range_max).
    """

    def __init__(self, params: UltrasonicParams, mounts, rng=None):
        params.validate()
        self.params, self.mounts = params, [tuple(m) for m in mounts]
        self.rng = rng if rng is not None else np.random.default_rng(0)
        half = math.radians(params.field_of_view_deg) / 2
        self._spread = np.linspace(-half, half, params.rays) if params.rays > 1 else np.zeros(1)

    def ranges(self, pose, obstacles, t: float = 0.0, shore=None) -> np.ndarray:
        p = self.params
        if not self.mounts:
            return np.zeros(0, dtype=np.float32)
        sp = np.array([sensor_pose(pose, m) for m in self.mounts])
        k = len(self._spread)
        ox, oy = np.repeat(sp[:, 0], k), np.repeat(sp[:, 1], k)
        ang = (sp[:, 2][:, None] + self._spread[None, :]).ravel()
        r = cast(ox, oy, ang, obstacles, t, p.range_max, shore).reshape(-1, k).min(axis=1)
        n = len(r)
        r = r + p.noise * self.rng.standard_normal(n)
        r[self.rng.random(n) < p.dropout_rate] = np.inf
        r[r < p.range_min] = -np.inf
        r[r > p.range_max] = np.inf
        return r.astype(np.float32)
