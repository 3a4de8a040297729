"""CUBE: Combined Uncertainty and Bathymetry Estimator (Calder and Mayer 2003).

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.cube``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from . import s44
from .grid import Grid, GridSpec


@dataclass(frozen=True)
class CubeConfig:
    capture_scale: float = 0.05  # fraction of depth (bathycube default)
    capture_minimum: float = 0.5  # m (bathycube default)
    distance_exponent: float = 2.0
    horizontal_scale: float = 2.95  # k_h (CUBE's horizontal error scalar)
    gate: float = 4.0  # normalised distance that starts a new hypothesis
    queue_length: int = 11  # median pre-filter (bathycube default)

    def validate(self) -> None:
        if self.queue_length < 1 or self.queue_length % 2 == 0:
            raise ValueError("cube.queue_length must be odd and >= 1")
        for name in ("capture_scale", "capture_minimum", "distance_exponent", "gate"):
            if not getattr(self, name) > 0:
                raise ValueError(f"cube.{name} must be > 0")
        if self.horizontal_scale < 0:
            raise ValueError("cube.horizontal_scale must be >= 0")


class _Node:
    __slots__ = ("queue", "hyp")

    def __init__(self):
        # (depth, variance, east, north offset from the node) sorted by depth
        self.queue: list[tuple[float, float, float, float]] = []
        # [mean, variance, count, mean of the offered variances, Welford M2, plain mean,
        #  sum 1/v, sum dx/v, sum dy/v]
        self.hyp: list[list[float]] = []

    def offer(self, z: float, v: float, dx: float, dy: float, qlen: int, gate: float) -> None:
        bisect.insort(self.queue, (z, v, dx, dy))
        if len(self.queue) >= qlen:  # full: release the median
            self.assimilate(*self.queue.pop(len(self.queue) // 2), gate)

    def flush(self, gate: float) -> None:
        while self.queue:
            self.assimilate(*self.queue.pop(len(self.queue) // 2), gate)

    def assimilate(self, z: float, v: float, dx: float, dy: float, gate: float) -> None:
        best, best_d = None, math.inf
        for h in self.hyp:
            d = abs(z - h[0]) / math.sqrt(v + h[1])
            if d < best_d:
                best, best_d = h, d
        if best is None or best_d > gate:
            self.hyp.append([z, v, 1.0, v, 0.0, z, 1.0 / v, dx / v, dy / v])
            return
        k = best[1] / (best[1] + v)
        best[0] += k * (z - best[0])
        best[1] *= 1.0 - k
        best[2] += 1.0
        best[3] += (v - best[3]) / best[2]
        d = z - best[5]
        best[5] += d / best[2]
        best[4] += d * (z - best[5])
        best[6] += 1.0 / v
        best[7] += dx / v
        best[8] += dy / v


def _node_variance(h) -> float:
    """The hypothesis's sample variance (its offered variance with one sounding), never
    below the Kalman posterior: see the module docstring, step 4 (the centroid term is
    added once the grid's gradient is known)."""
    n = h[2]
    sample = h[4] / (n - 1) if n > 1 else h[3]
    return max(h[1], sample)


def _gradient(d: np.ndarray, res: float) -> tuple[np.ndarray, np.ndarray]:
    """East and North depth gradient of a grid (rows North to South): central
    differences where both neighbours have a depth, one-sided where one has, else 0."""

    def diff(a):  # along axis 1, toward increasing index
        out = np.full(a.shape, np.nan)
        out[:, 1:-1] = (a[:, 2:] - a[:, :-2]) / (2 * res)
        one = (a[:, 1:] - a[:, :-1]) / res
        fwd = np.full(a.shape, np.nan)
        fwd[:, :-1] = one
        bwd = np.full(a.shape, np.nan)
        bwd[:, 1:] = one
        for cand in (fwd, bwd):
            out = np.where(np.isfinite(out), out, cand)
        return np.where(np.isfinite(out), out, 0.0)

    return diff(d), -diff(d.T).T  # rows run South: North is -row


def cube_grid(x, y, z, tvu95, thu95, spec: GridSpec, cfg: CubeConfig | None = None):
    """CUBE grid of soundings (in the order given: their time order).

    Returns ``(Grid, extra)`` with ``extra`` holding ``hypotheses`` (per node) and
    ``strength`` (the chosen hypothesis's share of the node's soundings)."""
    cfg = cfg or CubeConfig()
    cfg.validate()
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    var = (np.asarray(tvu95, float) / s44.K_VERTICAL_95) ** 2
    sh = np.asarray(thu95, float) / s44.K_HORIZONTAL_95
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(z) & np.isfinite(var) & (var > 0)
    sh = np.where(np.isfinite(sh), sh, 0.0)
    res = spec.resolution
    nodes: dict[int, _Node] = {}
    xs0 = spec.x0 + 0.5 * res
    ys0 = spec.y1 - 0.5 * res
    for i in np.flatnonzero(ok):
        cap = max(cfg.capture_scale * z[i], cfg.capture_minimum, res)
        c_lo = max(0, math.ceil((x[i] - cap - xs0) / res))
        c_hi = min(spec.ncols - 1, math.floor((x[i] + cap - xs0) / res))
        r_lo = max(0, math.ceil((ys0 - (y[i] + cap)) / res))
        r_hi = min(spec.nrows - 1, math.floor((ys0 - (y[i] - cap)) / res))
        for row in range(r_lo, r_hi + 1):
            ny = ys0 - row * res
            for col in range(c_lo, c_hi + 1):
                nx = xs0 + col * res
                r = math.hypot(x[i] - nx, y[i] - ny)
                if r > cap:
                    continue
                v = var[i] * (
                    1.0 + ((r + cfg.horizontal_scale * sh[i]) / res) ** cfg.distance_exponent
                )
                key = row * spec.ncols + col
                node = nodes.get(key)
                if node is None:
                    node = nodes[key] = _Node()
                node.offer(float(z[i]), float(v), float(x[i] - nx), float(y[i] - ny),
                           cfg.queue_length, cfg.gate)  # fmt: skip
    n = spec.nrows * spec.ncols
    depth = np.full(n, np.nan)
    unc = np.full(n, np.nan)
    count = np.zeros(n, dtype=np.int64)
    nhyp = np.zeros(n, dtype=np.int64)
    strength = np.full(n, np.nan)
    spread = np.full(n, np.nan)
    shoal = np.full(n, np.nan)
    var_n = np.full(n, np.nan)
    cen_x = np.zeros(n)
    cen_y = np.zeros(n)
    for key in sorted(nodes):
        node = nodes[key]
        node.flush(cfg.gate)
        total = sum(h[2] for h in node.hyp)
        best = max(node.hyp, key=lambda h: (h[2], -h[1]))
        depth[key] = best[0]
        var_n[key] = _node_variance(best)
        cen_x[key], cen_y[key] = best[7] / best[6], best[8] / best[6]
        count[key] = int(total)
        nhyp[key] = len(node.hyp)
        strength[key] = best[2] / total
        means = [h[0] for h in node.hyp]
        spread[key] = max(means) - min(means)
        shoal[key] = min(means)
    shape = (spec.nrows, spec.ncols)
    gx, gy = _gradient(depth.reshape(shape), res)
    offset = gx.ravel() * cen_x + gy.ravel() * cen_y  # mean's depth at its centroid - node's
    unc = s44.K_VERTICAL_95 * np.sqrt(var_n + offset * offset)
    g = Grid(
        spec=spec,
        depth=depth.reshape(shape),
        uncertainty=unc.reshape(shape),
        count=count.reshape(shape),
        std=spread.reshape(shape),  # CUBE has no sample std: the spread of its hypotheses
        shoalest=shoal.reshape(shape),  # the shoalest hypothesis
        method="CUBE (Calder and Mayer 2003; number-of-samples disambiguation)",
    )
    return g, {"hypotheses": nhyp.reshape(shape), "strength": strength.reshape(shape)}
