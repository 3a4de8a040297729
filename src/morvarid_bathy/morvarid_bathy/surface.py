"""The interpolated surface between survey lines, its nodes flagged ``interpolated``.

Single-beam lines 25 m apart leave most nodes of a 2 m grid without a sounding. The
surface fills the empty nodes that lie inside the data nodes' triangulation (never
beyond the outermost data: no extrapolation) and within ``max_distance`` of a data
node, by linear interpolation over the Delaunay triangulation of the data nodes
(scipy). Data nodes keep their own depth and uncertainty.

The uncertainty of an interpolated node grows with its distance r to the nearest data
node: ``u(r) = sqrt(u_data^2 + (1.96 s(r))^2)`` at 95 %, where s(r) is the seabed's own
variability at lag r measured on the data: the empirical structure function
``s(r) = sqrt(mean((z_i - z_j)^2))`` over pairs of data nodes about r apart (a
sample of up to ``max_nodes`` data nodes, fixed seed), made non-decreasing. That is the
error of taking the nearest data node's depth; linear interpolation between two lines
does better, so it is on the safe side; it assumes the seabed varies alike across
and along the lines. Whether it holds 93-97 % of the errors (leave one line out) is
the calibration step still to come.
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
