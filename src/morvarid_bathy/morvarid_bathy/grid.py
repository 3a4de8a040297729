"""Depth grids from soundings: vectorised binning (numpy bincount), per node statistics.

The grid is aligned to multiples of the resolution in the projected (UTM) coordinates,
so the same soundings always give the same nodes. Node (row, col) covers
``[x0 + col res, x0 + (col + 1) res) x [y1 - (row + 1) res, y1 - row res)`` (rows
from North to South, as a GeoTIFF stores them).

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.grid``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import s44


@dataclass
class GridSpec:
    x0: float  # west edge, m
    y1: float  # north edge, m
    resolution: float
    ncols: int
    nrows: int

    @classmethod
    def covering(cls, x, y, resolution: float, pad: int = 0) -> GridSpec:
        if not resolution > 0:
            raise ValueError("resolution must be > 0")
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if len(x) == 0:
            raise ValueError("no soundings to grid")
        r = float(resolution)
        x0 = (math.floor(float(np.min(x)) / r) - pad) * r
        y1 = (math.floor(float(np.max(y)) / r) + 1 + pad) * r
        ncols = int(math.floor((float(np.max(x)) - x0) / r)) + 1 + pad
        nrows = int(math.floor((y1 - float(np.min(y))) / r)) + 1 + pad
        if ncols * nrows > 50_000_000:
            raise ValueError(f"a {ncols} x {nrows} grid is too large: raise the resolution")
        return cls(x0, y1, r, ncols, nrows)

    def index(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        col = np.floor((np.asarray(x, float) - self.x0) / self.resolution).astype(np.int64)
        row = np.floor((self.y1 - np.asarray(y, float)) / self.resolution).astype(np.int64)
        return row, col

    def node_centres(self) -> tuple[np.ndarray, np.ndarray]:
        xs = self.x0 + (np.arange(self.ncols) + 0.5) * self.resolution
        ys = self.y1 - (np.arange(self.nrows) + 0.5) * self.resolution
        return xs, ys


@dataclass
class Grid:
    spec: GridSpec
    depth: np.ndarray  # (nrows, ncols), nan where empty
    uncertainty: np.ndarray  # 95 %
    count: np.ndarray  # int
    std: np.ndarray
    shoalest: np.ndarray
    method: str = "uncertainty-weighted mean"


def _flat_index(spec: GridSpec, x, y):
    row, col = spec.index(x, y)
    inside = (row >= 0) & (row < spec.nrows) & (col >= 0) & (col < spec.ncols)
    return row * spec.ncols + col, inside


def plain_mean(x, y, z, spec: GridSpec) -> np.ndarray:
    """The plain (unweighted) mean per node: the baseline compared with scipy."""
    flat, inside = _flat_index(spec, x, y)
    n = spec.nrows * spec.ncols
    cnt = np.bincount(flat[inside], minlength=n)
    s = np.bincount(flat[inside], weights=np.asarray(z, float)[inside], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s / cnt
    return np.where(cnt > 0, mean, np.nan).reshape(spec.nrows, spec.ncols)


def weighted_grid(x, y, z, tvu95, spec: GridSpec) -> Grid:
    """Uncertainty-weighted mean grid and its node statistics (see the module doc)."""
    z = np.asarray(z, float)
    u = np.asarray(tvu95, float)
    ok = np.isfinite(z) & np.isfinite(u) & (u > 0) & np.isfinite(x) & np.isfinite(y)
    flat, inside = _flat_index(spec, np.asarray(x, float), np.asarray(y, float))
    m = ok & inside
    f, zz, uu = flat[m], z[m], u[m]
    n = spec.nrows * spec.ncols
    sig = uu / s44.K_VERTICAL_95
    w = 1.0 / (sig * sig)
    cnt = np.bincount(f, minlength=n)
    sw = np.bincount(f, weights=w, minlength=n)
    swz = np.bincount(f, weights=w * zz, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = swz / sw
        dev = zz - mean[f]
        var = np.bincount(f, weights=w * dev * dev, minlength=n) / sw
        mean_tvu = np.bincount(f, weights=uu, minlength=n) / cnt
    std = np.sqrt(var)
    unc = np.maximum(mean_tvu, s44.K_VERTICAL_95 * std)
    # shoalest: group by node (one integer sort) and take each group's minimum
    order = np.argsort(f, kind="stable")
    fs = f[order]
    shoal = np.full(n, np.nan)
    if len(fs):
        starts = np.flatnonzero(np.concatenate([[True], fs[1:] != fs[:-1]]))
        shoal[fs[starts]] = np.minimum.reduceat(zz[order], starts)
    empty = cnt == 0

    def shape(a, fill=np.nan):
        a = np.where(empty, fill, a)
        return a.reshape(spec.nrows, spec.ncols)

    return Grid(
        spec=spec,
        depth=shape(mean),
        uncertainty=shape(unc),
        count=cnt.reshape(spec.nrows, spec.ncols).astype(np.int64),
        std=shape(std),
        shoalest=shape(shoal),
    )
