"""The path the guidance tracks: a polyline with arc length, tangents, curvature, kinds.

``TrackPath`` wraps the plan's points (optionally behind a transit leg from the boat to
the start point), and ``project`` finds the boat's foot point near the current
progress: the piece index, the arc length s, the signed cross-track error e (+ to port
of the path direction, the Serret-Frenet lateral coordinate of Fossen 2011 sec. 10.3)
and the tangent angle (interpolated between the vertex tangents so that sampled arcs
give a smooth reference). The search window only moves forward from the progress hint,
so a turn that passes near an earlier line cannot make the boat jump back to it.

Pure module: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KIND_CODES = {"transit": 0, "lead_in": 1, "line": 2, "lead_out": 3, "turn": 4}
KIND_NAMES = {v: k for k, v in KIND_CODES.items()}


@dataclass(frozen=True)
class Projection:
    index: int  # piece index (points index .. index + 1)
    t: float  # 0..1 along the piece
    s: float  # arc length of the foot point, m
    e: float  # cross-track error, m, + to port of the path direction
    angle: float  # path tangent angle at the foot point, rad ENU
    foot: tuple[float, float]
    kind: str
    line: int  # survey line index of the piece (-1 for turns and transit)
    curvature: float  # 1/m, + counter-clockwise


class TrackPath:
    """Polyline of ``points`` (N, 2) with a kind and a line index per piece (N-1)."""

    def __init__(self, points: np.ndarray, kinds: np.ndarray, lines: np.ndarray):
        pts = np.asarray(points, float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("a track path needs at least 2 points")
        # drop zero-length pieces (repeated points) so every piece has a direction
        seg = np.diff(pts, axis=0)
        keep = np.hypot(seg[:, 0], seg[:, 1]) > 1e-9
        if not keep.all():
            idx = np.concatenate([[0], np.flatnonzero(keep) + 1])
            pts = pts[idx]
            kinds = np.asarray(kinds)[keep]
            lines = np.asarray(lines)[keep]
            seg = np.diff(pts, axis=0)
        if len(pts) < 2:
            raise ValueError("a track path needs at least 2 distinct points")
        self.points = pts
        self.kinds = np.asarray(kinds, dtype=int)
        self.lines = np.asarray(lines, dtype=int)
        self.seg = seg
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.s[-1])
        self.angle = np.arctan2(seg[:, 1], seg[:, 0])
        n = len(pts)
        # vertex tangents (mean direction of the neighbouring pieces) and curvature
        vt = np.empty(n)
        vt[0], vt[-1] = self.angle[0], self.angle[-1]
        turn = np.zeros(n)
        if n > 2:
            dth = np.remainder(np.diff(self.angle) + np.pi, 2 * np.pi) - np.pi
            vt[1:-1] = self.angle[:-1] + 0.5 * dth
            turn[1:-1] = dth / (0.5 * (self.seg_len[:-1] + self.seg_len[1:]))
        self.vertex_tangent = vt
        self.vertex_curvature = turn
        self.curvature = 0.5 * (turn[:-1] + turn[1:])

    @property
    def n_pieces(self) -> int:
        return len(self.seg)

    def project(self, p, hint: int = 0, back: int = 2, ahead: int = 40) -> Projection:
        """Foot point of ``p`` on pieces [hint - back, hint + ahead] (the nearest one)."""
        lo = max(0, int(hint) - back)
        hi = min(self.n_pieces, int(hint) + ahead + 1)
        a = self.points[lo:hi]
        v = self.seg[lo:hi]
        ln2 = self.seg_len[lo:hi] ** 2
        px, py = float(p[0]), float(p[1])
        t = ((px - a[:, 0]) * v[:, 0] + (py - a[:, 1]) * v[:, 1]) / ln2
        np.clip(t, 0.0, 1.0, out=t)
        fx = a[:, 0] + t * v[:, 0]
        fy = a[:, 1] + t * v[:, 1]
        d2 = (px - fx) ** 2 + (py - fy) ** 2
        k = int(np.argmin(d2 - 1e-9 * np.arange(len(d2))))  # ties: the farther piece
        i = lo + k
        tk = float(t[k])
        vx, vy = self.seg[i]
        ln = self.seg_len[i]
        e = ((px - fx[k]) * (-vy) + (py - fy[k]) * vx) / ln
        th0, th1 = self.vertex_tangent[i], self.vertex_tangent[i + 1]
        angle = th0 + tk * math.remainder(th1 - th0, 2 * math.pi)
        return Projection(
            index=i,
            t=tk,
            s=float(self.s[i] + tk * ln),
            e=float(e),
            angle=math.remainder(angle, 2 * math.pi),
            foot=(float(fx[k]), float(fy[k])),
            kind=KIND_NAMES[int(self.kinds[i])],
            line=int(self.lines[i]),
            curvature=float(self.curvature[i]),
        )

    def nearest_point(self, p, first: int = 0, last: int | None = None) -> int:
        """Index of the path point nearest ``p`` among points[first..last]."""
        last = len(self.points) - 1 if last is None else last
        q = self.points[first : last + 1]
        return first + int(np.argmin(np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])))

    def speed_profile(
        self, speed: float, lat_accel: float, min_speed: float, decel: float, end_speed: float
    ) -> np.ndarray:
        """Desired speed at each point: the turn limit sqrt(a_lat R), reached by braking.

        u_lim = clamp(sqrt(lat_accel / |kappa|), min_speed, speed) at each vertex, then a
        backward pass u_i = min(u_lim_i, sqrt(u_{i+1}^2 + 2 decel ds)) so the boat has
        slowed when a turn (or the end, ``end_speed``) comes: the paper's boat slows in
        turns.
        """
        kap = np.abs(self.vertex_curvature)
        with np.errstate(divide="ignore"):
            lim = np.where(kap > 1e-6, np.sqrt(lat_accel / np.maximum(kap, 1e-12)), speed)
        lim = np.clip(lim, min(min_speed, speed), speed)
        lim[-1] = min(lim[-1], end_speed)
        out = lim.copy()
        for i in range(len(out) - 2, -1, -1):
            out[i] = min(out[i], math.sqrt(out[i + 1] ** 2 + 2.0 * decel * self.seg_len[i]))
        return out
