"""Message-edge conversions of the EKF node (pure: no rclpy, no message classes).

- geodetic -> map ENU about the datum with pymap3d (``geodetic2enu``), not flat-earth
  code of our own;
- ENU yaw <-> quaternion about z (REP-103: yaw 0 = East, counter-clockwise);
- the filter's covariance blocks -> the row-major 6x6 arrays of nav_msgs/Odometry
  (pose: x, y, z, roll, pitch, yaw; twist: vx, vy, vz, wx, wy, wz). The 3-DOF filter
  does not estimate z, roll, pitch (nor heave, roll and pitch rates): their variances
  are set to ``NOT_ESTIMATED_VAR`` with no cross terms, the REP-105 way of saying
  "unknown" without claiming a value.
"""

from __future__ import annotations

import numpy as np
from morvarid_common import geodesy

from .model import PSI, U, V, X, Y
from .model import R as YAW_RATE

NOT_ESTIMATED_VAR = 1.0e6


def geodetic_to_enu(lat: float, lon: float, alt: float, datum) -> tuple[float, float]:
    """(east, north) in m of a WGS-84 point about ``datum = (lat0, lon0, alt0)`` (deg, m)."""
    e, n, _ = geodesy.geodetic_to_enu(lat, lon, alt, datum)
    return float(e), float(n)


def enu_to_geodetic(e: float, n: float, datum, up: float = 0.0) -> tuple[float, float, float]:
    """Inverse of ``geodetic_to_enu`` (deg, deg, m); used by tests and simulators."""
    lat, lon, alt = geodesy.enu_to_geodetic(e, n, up, datum)
    return float(lat), float(lon), float(alt)


def _block(P: np.ndarray, idx, slots) -> list[float]:
    out = np.zeros((6, 6))
    for k in range(6):
        out[k, k] = NOT_ESTIMATED_VAR
    for a, i in zip(slots, idx, strict=True):
        for b, j in zip(slots, idx, strict=True):
            out[a, b] = P[i, j]
    return [float(v) for v in out.reshape(-1)]


def pose_covariance(P: np.ndarray) -> list[float]:
    """Odometry pose covariance (36, row-major) from the filter's x, y, psi block."""
    return _block(P, (X, Y, PSI), (0, 1, 5))


def twist_covariance(P: np.ndarray) -> list[float]:
    """Odometry twist covariance (36, row-major) from the filter's u, v, r block."""
    return _block(P, (U, V, YAW_RATE), (0, 1, 5))


def current_covariance(P: np.ndarray, c: int) -> list[float]:
    """TwistWithCovariance covariance of the water current (linear x/y = east/north)."""
    return _block(P, (c, c + 1), (0, 1))
