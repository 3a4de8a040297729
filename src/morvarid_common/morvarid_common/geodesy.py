"""Geodetic (WGS-84) <-> map ENU about a datum: the one place pymap3d is called.

``datum`` = (lat0 deg, lon0 deg, alt0 m); the default map origin is
``contract.DEFAULT_DATUM``. Floats in give floats out, numpy arrays give arrays.
"""

from __future__ import annotations

import pymap3d


def geodetic_to_enu(lat, lon, alt, datum):
    """(east, north, up) in m of WGS-84 (lat, lon deg, alt m) about ``datum``."""
    return pymap3d.geodetic2enu(lat, lon, alt, datum[0], datum[1], datum[2])


def enu_to_geodetic(east, north, up, datum):
    """(lat deg, lon deg, alt m) of an ENU point (m) about ``datum``."""
    return pymap3d.enu2geodetic(east, north, up, datum[0], datum[1], datum[2])
