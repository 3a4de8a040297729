"""Bathymetric coverage actually insonified, and the S-44 order it allows.

Each clean sounding insonifies a disc of radius ``D tan(beam / 2)`` (D its depth below
the transducer, beam its sounder's full beam width) about its position. The discs are
rasterised on a fine raster (``cell``, 0.1 m by default: well under the footprint of
this boat's 8 degree beams at 3 m, 0.21 m) and their union is compared with the survey
area: the convex hull of the soundings (for parallel lines, the area between the outer
lines). S-44 Ed. 6 asks 100 % coverage for Exclusive, Special and 1a, 5 % for 1b and 2.
A boat with three 8 degree beams 0.6 m apart on lines 25 m apart covers about 5 % at 3
m and 10 % at 10 m: Order 1b is the honest claim.
"""

from __future__ import annotations

import numpy as np

from . import s44


def convex_hull(x, y) -> np.ndarray:
    """Vertices (K, 2) of the convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.column_stack([np.asarray(x, float), np.asarray(y, float)]), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(tuple(p))
    upper: list = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(tuple(p))
    return np.asarray(lower[:-1] + upper[:-1])


def polygon_area(poly) -> float:
    p = np.asarray(poly, float)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _inside(poly, px, py) -> np.ndarray:
    """Points inside a convex counter-clockwise polygon."""
    ok = np.ones(px.shape, dtype=bool)
    n = len(poly)
    for i in range(n):
        x0, y0 = poly[i]
        x1, y1 = poly[(i + 1) % n]
        ok &= (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0) >= -1e-9
    return ok


def footprint_radius(below_transducer, beam_width_deg) -> np.ndarray:
    d = np.maximum(np.asarray(below_transducer, float), 0.0)
    return d * np.tan(np.radians(np.asarray(beam_width_deg, float)) / 2.0)


def insonified(x, y, radius, cell: float = 0.1, chunk: int = 20000) -> dict:
    """Share of the soundings' convex hull covered by their footprint discs."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    r = np.asarray(radius, float)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(r) & (r > 0)
    x, y, r = x[ok], y[ok], r[ok]
    hull = convex_hull(x, y)
    area = polygon_area(hull)
    if area <= 0 or not len(x):
        return {"area_m2": area, "insonified_m2": 0.0, "share": float("nan"), "cell_m": cell}
    x0, y0 = float(hull[:, 0].min()), float(hull[:, 1].min())
    nx = int(np.ceil((hull[:, 0].max() - x0) / cell)) + 1
    ny = int(np.ceil((hull[:, 1].max() - y0) / cell)) + 1
    if nx * ny > 200_000_000:
        raise ValueError(f"coverage raster {nx} x {ny} too large: raise the cell size")
    hit = np.zeros(nx * ny, dtype=bool)
    k = int(np.ceil(r.max() / cell))
    ox, oy = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    ox, oy = ox.ravel(), oy.ravel()
    for s in range(0, len(x), chunk):
        cx = np.floor((x[s : s + chunk] - x0) / cell).astype(np.int64)
        cy = np.floor((y[s : s + chunk] - y0) / cell).astype(np.int64)
        gx = cx[:, None] + ox[None, :]
        gy = cy[:, None] + oy[None, :]
        # cell centres within the disc of each sounding
        dx = x0 + (gx + 0.5) * cell - x[s : s + chunk, None]
        dy = y0 + (gy + 0.5) * cell - y[s : s + chunk, None]
        m = (dx * dx + dy * dy <= r[s : s + chunk, None] ** 2) & (gx >= 0) & (gx < nx)
        m &= (gy >= 0) & (gy < ny)
        hit[(gy * nx + gx)[m]] = True
    iy, ix = np.divmod(np.flatnonzero(hit), nx)
    inside = _inside(hull, x0 + (ix + 0.5) * cell, y0 + (iy + 0.5) * cell)
    covered = float(np.count_nonzero(inside)) * cell * cell
    return {"area_m2": area, "insonified_m2": covered, "share": covered / area, "cell_m": cell}


def order_allowed(share: float) -> str | None:
    """The strictest S-44 order whose coverage requirement the share meets."""
    if not np.isfinite(share):
        return None
    for o in s44.ORDERS:
        if share >= o.coverage - 1e-9:
            return o.name
    return None
