"""Insonified coverage: three 8 degree beams 0.6 m apart on lines 25 m apart."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_bathy import coverage


def _lines(depth_below, n_lines=5, spacing=25.0, length=100.0, step=0.2):
    r = depth_below * math.tan(math.radians(4.0))
    xs, ys = [], []
    for k in range(n_lines):
        x = np.arange(0.0, length, step)
        for dy in (-0.6, 0.0, 0.6):
            xs.append(x)
            ys.append(np.full_like(x, k * spacing + dy))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return x, y, np.full(len(x), r), r


@pytest.mark.parametrize("depth", [3.0, 10.0])
def test_coverage_of_three_beams_is_their_footprints_over_the_hull(depth):
    x, y, rad, r = _lines(depth)
    c = coverage.insonified(x, y, rad)
    area = 100.0 * (4 * 25.0 + 1.2) - 0.2 * (4 * 25.0 + 1.2)  # hull of the centres
    assert c["area_m2"] == pytest.approx(area, rel=1e-3)
    # swath per line: the union of three discs (gaps between them at 3 m, overlap at 10 m)
    gaps = 2 * r < 0.6
    swath = 3 * 2 * r if gaps else 1.2 + 2 * r
    # outer lines: only the part inside the hull (from their outer beam's centre) counts
    outer = 5 * r if gaps else 1.2 + r
    expect = (3 * swath + 2 * outer) * 100.0 / area
    assert c["share"] == pytest.approx(expect, rel=0.05)
    assert coverage.order_allowed(c["share"]) == "1b"


def test_full_coverage_allows_special_and_hull_helpers():
    assert coverage.order_allowed(1.0) == "Exclusive"
    assert coverage.order_allowed(0.04) is None
    hull = coverage.convex_hull([0, 1, 1, 0, 0.5], [0, 0, 1, 1, 0.5])
    assert len(hull) == 4 and coverage.polygon_area(hull) == pytest.approx(1.0)
