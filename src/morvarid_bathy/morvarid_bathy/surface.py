"""The interpolated surface between survey lines, its nodes flagged ``interpolated``.

Single-beam lines 25 m apart leave most nodes of a 2 m grid without a sounding. The
surface fills the empty nodes that lie inside the data nodes' triangulation (never
beyond the outermost data: no extrapolation) and within ``max_distance`` of a data
node, by linear interpolation over the Delaunay triangulation of the data nodes
(scipy). Data nodes keep their own depth and uncertainty.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.surface``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import cKDTree

from . import s44
from .grid import Grid


@dataclass
class Surface:
    depth: np.ndarray
    uncertainty: np.ndarray  # 95 %
    interpolated: np.ndarray  # bool: filled by interpolation
    distance: np.ndarray  # m to the nearest data node (0 on data nodes)
    lags: np.ndarray  # structure function: lag, m
    sigma_at_lag: np.ndarray  # its 1-sigma depth difference, m
    max_distance: float


def structure_function(x, y, z, resolution: float, max_lag: float, max_nodes: int = 3000,
                       seed: int = 0):  # fmt: skip
    """Lags (the mean separation in each ``resolution`` bin, m) and the RMS depth
    difference of the node pairs in each bin."""
    x, y, z = (np.asarray(a, float) for a in (x, y, z))
    if len(x) > max_nodes:
        pick = np.sort(np.random.default_rng(seed).choice(len(x), max_nodes, replace=False))
        x, y, z = x[pick], y[pick], z[pick]
    tree = cKDTree(np.column_stack([x, y]))
    pairs = tree.query_pairs(max_lag, output_type="ndarray")
    nb = max(int(np.ceil(max_lag / resolution)), 1)
    edges = np.arange(nb + 1) * resolution
    lags = 0.5 * (edges[:-1] + edges[1:])
    if len(pairs) == 0:
        return lags, np.full(nb, np.nan)
    i, j = pairs[:, 0], pairs[:, 1]
    r = np.hypot(x[i] - x[j], y[i] - y[j])
    d2 = (z[i] - z[j]) ** 2
    b = np.clip((r / resolution).astype(np.int64), 0, nb - 1)
    cnt = np.bincount(b, minlength=nb)
    s = np.bincount(b, weights=d2, minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(s / cnt)
        mean_r = np.bincount(b, weights=r, minlength=nb) / cnt
    lags = np.where(cnt > 0, mean_r, lags)  # the pairs' mean lag in each bin
    rms[cnt < 10] = np.nan
    return lags, rms


def interpolate(grid: Grid, max_distance: float = 30.0) -> Surface:
    sp = grid.spec
    xs, ys = sp.node_centres()
    gx, gy = np.meshgrid(xs, ys)
    data = grid.count > 0
    depth = np.where(data, grid.depth, np.nan)
    unc = np.where(data, grid.uncertainty, np.nan)
    interp = np.zeros(data.shape, dtype=bool)
    dist = np.where(data, 0.0, np.nan)
    px, py, pz, pu = gx[data], gy[data], grid.depth[data], grid.uncertainty[data]
    lags, sig = structure_function(px, py, pz, sp.resolution, max_distance)
    ok = np.isfinite(sig)
    if len(px) >= 3 and ok.any():
        sig_f = np.maximum.accumulate(np.where(ok, sig, 0.0))  # non-decreasing with lag
        tree = cKDTree(np.column_stack([px, py]))
        empty = ~data
        qx, qy = gx[empty], gy[empty]
        dnn, inn = tree.query(np.column_stack([qx, qy]))
        try:
            z = LinearNDInterpolator(np.column_stack([px, py]), pz)(qx, qy)
        except Exception:  # degenerate (collinear) data nodes: nothing to interpolate
            z = np.full(qx.shape, np.nan)
        use = np.isfinite(z) & (dnn <= max_distance)
        s_r = np.interp(dnn, np.concatenate([[0.0], lags[ok]]), np.concatenate([[0.0], sig_f[ok]]))
        u = np.sqrt(pu[inn] ** 2 + (s44.K_VERTICAL_95 * s_r) ** 2)
        vals = np.full(qx.shape, np.nan)
        vals[use] = z[use]
        depth[empty] = vals
        uu = np.full(qx.shape, np.nan)
        uu[use] = u[use]
        unc[empty] = uu
        dd = np.full(qx.shape, np.nan)
        dd[use] = dnn[use]
        dist[empty] = dd
        ii = np.zeros(qx.shape, dtype=bool)
        ii[use] = True
        interp[empty] = ii
    return Surface(depth, unc, interp, dist, lags, sig, max_distance)


def segment_lines(t, x, y, yaw_deg, max_turn_deg: float = 20.0, min_length: float = 50.0):
    """Survey line number of each sounding (-1 in turns and short runs).

    Soundings in time order; a line is a run whose heading stays within
    ``max_turn_deg`` of the run's first heading and that covers ``min_length`` m."""
    t = np.asarray(t, float)
    order = np.argsort(t, kind="stable")
    yaw = np.asarray(yaw_deg, float)[order]
    xs, ys = np.asarray(x, float)[order], np.asarray(y, float)[order]
    out = np.full(len(t), -1, dtype=np.int64)
    start, line = 0, 0
    for i in range(1, len(t) + 1):
        turned = i == len(t) or abs((yaw[i] - yaw[start] + 180.0) % 360.0 - 180.0) > max_turn_deg
        if turned:
            seg = slice(start, i)
            if (
                i - start >= 2
                and np.hypot(xs[i - 1] - xs[start], ys[i - 1] - ys[start]) >= min_length
            ):
                out[order[seg]] = line
                line += 1
            start = i
    return out


def leave_one_line_out(x, y, z, tvu, line, spec, max_distance: float = 30.0) -> dict:
    """Interpolate each line's nodes from the other lines' soundings and compare them
    with the line's own node depths: the share of differences inside the combined 95 %
    uncertainty ``sqrt(u_interpolated^2 + u_node^2)`` (the target is 93-97 %)."""
    from .grid import weighted_grid

    x, y, z, tvu, line = (np.asarray(a) for a in (x, y, z, tvu, line))
    full = weighted_grid(x, y, z, tvu, spec)
    diffs, bounds, per = [], [], {}
    for k in sorted(set(int(v) for v in line if v >= 0)):
        rest = line != k
        g = weighted_grid(x[rest], y[rest], z[rest], tvu[rest], spec)
        s = interpolate(g, max_distance)
        own = weighted_grid(x[line == k], y[line == k], z[line == k], tvu[line == k], spec)
        m = (own.count > 0) & s.interpolated
        if not m.any():
            per[k] = {"nodes": 0}
            continue
        d = s.depth[m] - own.depth[m]
        b = np.sqrt(s.uncertainty[m] ** 2 + own.uncertainty[m] ** 2)
        diffs.append(d)
        bounds.append(b)
        per[k] = {"nodes": int(m.sum()), "share_within": float(np.mean(np.abs(d) <= b)),
                  "rms_m": float(np.sqrt(np.mean(d * d)))}  # fmt: skip
    del full
    if not diffs:
        return {"lines": len(per), "nodes": 0, "share_within": float("nan"), "per_line": per}
    d, b = np.concatenate(diffs), np.concatenate(bounds)
    return {
        "lines": len(per),
        "nodes": int(len(d)),
        "share_within": float(np.mean(np.abs(d) <= b)),
        "rms_m": float(np.sqrt(np.mean(d * d))),
        "per_line": per,
    }
