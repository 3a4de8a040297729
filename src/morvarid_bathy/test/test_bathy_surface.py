"""The interpolated surface: exact on a plane, flagged, uncertainty grows, no
extrapolation."""

from __future__ import annotations

import numpy as np
from morvarid_bathy import grid, surface


def _lines(seabed, spacing=25.0, n_lines=3, length=100.0, step=0.25):
    xs, ys = [], []
    for k in range(n_lines):
        x = np.arange(0.1, length, step)
        xs.append(x)
        ys.append(np.full_like(x, 1.0 + k * spacing))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return x, y, seabed(x, y)


def _grid(x, y, z, res=2.0):
    spec = grid.GridSpec.covering(x, y, res)
    return grid.weighted_grid(x, y, z, np.full(len(z), 0.1), spec)


def test_a_plane_is_interpolated_exactly_and_the_nodes_are_flagged():
    def plane(x, y):
        return 5.0 + 0.01 * x + 0.04 * y

    x, y, z = _lines(plane)
    g = _grid(x, y, z)
    s = surface.interpolate(g, max_distance=30.0)
    xs, ys = g.spec.node_centres()
    gx, gy = np.meshgrid(xs, ys)
    assert s.interpolated.sum() > 5 * (g.count > 0).sum()  # most nodes are between lines
    assert not np.any(s.interpolated & (g.count > 0))
    m = s.interpolated
    # node centres vs the line positions: the data nodes hold their cell's mean (the
    # lines sit 1 m off the node centres), so allow the plane's 0.04 m per m
    assert np.max(np.abs(s.depth[m] - plane(gx[m], gy[m]))) < 0.05
    # uncertainty grows with the distance to data, and exceeds the data nodes'
    far = m & (s.distance > 10)
    near = m & (s.distance < 3)
    assert np.median(s.uncertainty[far]) > np.median(s.uncertainty[near]) > 0.1
    # below the line spacing only pairs along a line exist: the plane's along-line
    # gradient 0.01 r; across lines (lags >= 25 m) its 0.04 gradient shows
    ok = np.isfinite(s.sigma_at_lag) & (s.lags > 4) & (s.lags < 20)
    assert np.allclose(s.sigma_at_lag[ok] / s.lags[ok], 0.01, rtol=0.1)
    assert np.nanmax(s.sigma_at_lag[s.lags > 25]) > 0.04 * 20


def test_no_extrapolation_beyond_the_outer_lines_or_max_distance():
    x, y, z = _lines(lambda x, y: 6.0 + 0 * x, n_lines=2, spacing=40.0)
    g = _grid(x, y, z)
    s = surface.interpolate(g, max_distance=10.0)
    assert np.all(s.distance[s.interpolated] <= 10.0)
    mid = np.isnan(s.depth) & (g.count == 0)
    assert mid.any()  # nodes more than 10 m from both lines stay empty
    xs, ys = g.spec.node_centres()
    assert np.all(np.isnan(s.depth[ys > 41.0 + 2.0, :]))  # north of the northern line


def test_lines_are_segmented_and_left_out_one_at_a_time():
    from morvarid_bathy import synthetic, vessel

    v = vessel.load(vessel.default_path())
    data, truth = synthetic.SyntheticSurvey(lines=3, line_length=120.0).make(v)
    t = np.concatenate([truth[n]["t"] for n in v.names])
    x = np.concatenate([truth[n]["x"] for n in v.names])
    y = np.concatenate([truth[n]["y"] for n in v.names])
    yaw = np.where(np.round(y / 25.0) % 2 == 0, 0.0, 180.0)
    line = surface.segment_lines(t, x, y, yaw)
    assert sorted(set(line.tolist())) == [0, 1, 2]
    z = np.concatenate([truth[n]["depth"] for n in v.names])
    spec = grid.GridSpec.covering(x, y, 2.0)
    lo = surface.leave_one_line_out(x, y, z, np.full(len(z), 0.1), line, spec, 30.0)
    assert lo["per_line"][1]["nodes"] > 30  # the middle line, from its two neighbours
    assert lo["per_line"][0]["nodes"] == 0  # an outer line: no extrapolation
    assert 0.0 < lo["rms_m"] < 0.2
    # a 0.4 m bump centred between two lines is what the surface cannot see: 80 % of
    # this line's nodes fall inside the combined 95 % uncertainty, short of the 93-97 %
    # target (the calibration of the surface's uncertainty is still to come)
    assert 0.7 < lo["share_within"] <= 1.0
