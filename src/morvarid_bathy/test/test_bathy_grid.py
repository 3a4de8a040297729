"""Gridding: the plain mean equals scipy's binned mean; weighted node statistics."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_bathy import grid
from scipy.stats import binned_statistic_2d


def test_plain_mean_equals_scipy_binned_statistic_2d():
    rng = np.random.default_rng(3)
    n = 20_000
    x = rng.uniform(711000.3, 711151.7, n)
    y = rng.uniform(4081000.2, 4081060.9, n)
    z = rng.uniform(4.0, 9.0, n)
    spec = grid.GridSpec.covering(x, y, 2.0)
    mine = grid.plain_mean(x, y, z, spec)
    xe = spec.x0 + np.arange(spec.ncols + 1) * spec.resolution
    ye = spec.y1 - np.arange(spec.nrows + 1)[::-1] * spec.resolution
    ref = binned_statistic_2d(x, y, z, "mean", bins=[xe, ye]).statistic  # [col, row south-up]
    ref = ref.T[::-1, :]
    assert mine.shape == ref.shape
    both = np.isfinite(ref)
    assert np.array_equal(both, np.isfinite(mine))
    assert np.max(np.abs(mine[both] - ref[both])) < 1e-9


def test_grid_is_aligned_to_multiples_of_the_resolution():
    spec = grid.GridSpec.covering(np.array([101.3, 150.2]), np.array([7.9, 33.1]), 2.0)
    assert spec.x0 % 2.0 == 0 and spec.y1 % 2.0 == 0
    assert spec.x0 <= 101.3 and spec.x0 + spec.ncols * 2.0 > 150.2
    assert spec.y1 > 33.1 and spec.y1 - spec.nrows * 2.0 <= 7.9


def test_weighted_node_statistics():
    # two soundings in one node: 5.0 m (TVU 0.1) and 5.3 m (TVU 0.2); one in another
    x = np.array([0.5, 0.6, 3.5])
    y = np.array([0.5, 0.4, 0.5])
    z = np.array([5.0, 5.3, 7.0])
    tvu = np.array([0.1, 0.2, 0.3])
    spec = grid.GridSpec(x0=0.0, y1=2.0, resolution=2.0, ncols=2, nrows=1)
    g = grid.weighted_grid(x, y, z, tvu, spec)
    w = 1 / (tvu[:2] / 1.96) ** 2
    mean = np.sum(w * z[:2]) / w.sum()
    assert g.depth[0, 0] == pytest.approx(mean)
    assert g.count[0].tolist() == [2, 1]
    assert g.shoalest[0, 0] == 5.0
    std = np.sqrt(np.sum(w * (z[:2] - mean) ** 2) / w.sum())
    assert g.std[0, 0] == pytest.approx(std)
    assert g.uncertainty[0, 0] == pytest.approx(max(0.15, 1.96 * std))
    assert g.depth[0, 1] == pytest.approx(7.0) and g.std[0, 1] == pytest.approx(0.0)
    assert g.uncertainty[0, 1] == pytest.approx(0.3)


def test_empty_nodes_are_nan_and_count_zero():
    spec = grid.GridSpec(x0=0.0, y1=4.0, resolution=2.0, ncols=2, nrows=2)
    g = grid.weighted_grid(np.array([0.5]), np.array([3.5]), np.array([6.0]), np.array([0.2]), spec)
    assert g.count.tolist() == [[1, 0], [0, 0]]
    assert np.isnan(g.depth[1, 1]) and np.isnan(g.uncertainty[0, 1])
