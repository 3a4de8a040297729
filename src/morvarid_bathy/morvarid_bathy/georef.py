"""Georeferencing: ping time, pose at the ping, transducer position, UTM coordinates.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.georef``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from morvarid_common import geodesy
from morvarid_common.angles import wrap_pi
from pyproj import CRS, Transformer
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info


def rotate(lever, yaw, pitch=0.0, roll=0.0) -> np.ndarray:
    """R(yaw, pitch, roll) @ lever for arrays of angles: (N, 3) ENU vectors.

    ``lever`` is one base_link vector (x fwd, y left, z up) or an (N, 3) array.
    """
    yaw = np.asarray(yaw, dtype=float)
    n = yaw.shape[0] if yaw.ndim else 1
    lev = np.broadcast_to(np.asarray(lever, dtype=float), (n, 3))
    lx, ly, lz = lev[:, 0], lev[:, 1], lev[:, 2]
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    # Rx(roll)
    ax, ay, az = lx, ly * cr - lz * sr, ly * sr + lz * cr
    # Ry(pitch)
    bx, by, bz = ax * cp + az * sp, ay, -ax * sp + az * cp
    # Rz(yaw)
    return np.column_stack([bx * cy - by * sy, bx * sy + by * cy, bz * np.ones_like(bx)])


@dataclass
class PoseSeries:
    """Odometry samples (times s, ENU x/y m, yaw rad, pose covariance parts)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    var_x: np.ndarray | None = None
    var_y: np.ndarray | None = None
    cov_xy: np.ndarray | None = None
    var_yaw: np.ndarray | None = None
    speed: np.ndarray | None = None  # speed through the water if known, else over ground

    def __post_init__(self):
        order = np.argsort(self.t, kind="stable")
        for name in ("t", "x", "y", "yaw", "var_x", "var_y", "cov_xy", "var_yaw", "speed"):
            v = getattr(self, name)
            if v is not None:
                setattr(self, name, np.asarray(v, dtype=float)[order])
        keep = np.concatenate([[True], np.diff(self.t) > 0])  # drop repeated stamps
        for name in ("t", "x", "y", "yaw", "var_x", "var_y", "cov_xy", "var_yaw", "speed"):
            v = getattr(self, name)
            if v is not None:
                setattr(self, name, v[keep])
        self.yaw_unwrapped = np.unwrap(self.yaw)
        if self.speed is None and len(self.t) > 1:
            dt = np.gradient(self.t)
            self.speed = np.hypot(np.gradient(self.x) / dt, np.gradient(self.y) / dt)

    def __len__(self) -> int:
        return len(self.t)

    def at(self, t) -> dict[str, np.ndarray]:
        """Pose interpolated at times ``t``; ``gap`` is the span of the two samples used
        (inf outside the series: such a ping has no pose)."""
        t = np.asarray(t, dtype=float)
        out = {
            "x": np.interp(t, self.t, self.x),
            "y": np.interp(t, self.t, self.y),
            "yaw": wrap_pi(np.interp(t, self.t, self.yaw_unwrapped)),
        }
        for name in ("var_x", "var_y", "cov_xy", "var_yaw", "speed"):
            v = getattr(self, name)
            out[name] = np.interp(t, self.t, v) if v is not None else np.full(t.shape, np.nan)
        i = np.searchsorted(self.t, t, side="right")
        inside = (i > 0) & (i < len(self.t))
        gap = np.full(t.shape, np.inf)
        ii = np.clip(i, 1, len(self.t) - 1)
        gap[inside] = (self.t[ii] - self.t[ii - 1])[inside]
        exact = (i > 0) & (self.t[np.clip(i - 1, 0, len(self.t) - 1)] == t)
        gap[exact & ~inside] = 0.0  # a ping exactly on the last sample
        out["gap"] = gap
        return out


@dataclass
class AttitudeSeries:
    """Roll and pitch samples (REP 103, rad)."""

    t: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        if len(self.t) == 0:
            return np.zeros(t.shape), np.zeros(t.shape)
        order = np.argsort(self.t, kind="stable")
        ts = np.asarray(self.t, float)[order]
        r = np.unwrap(np.asarray(self.roll, float)[order])
        p = np.asarray(self.pitch, float)[order]
        return wrap_pi(np.interp(t, ts, r)), np.interp(t, ts, p)


class Geodesy:
    """The map frame's datum and the survey's projected CRS (UTM zone of the datum)."""

    def __init__(self, lat0: float, lon0: float, h0: float = 0.0):
        if not (-80.0 <= lat0 <= 84.0 and -180.0 <= lon0 <= 180.0):
            raise ValueError(f"datum {lat0}, {lon0} is outside the UTM zones")
        self.lat0, self.lon0, self.h0 = float(lat0), float(lon0), float(h0)
        infos = query_utm_crs_info(
            datum_name="WGS 84",
            area_of_interest=AreaOfInterest(lon0, lat0, lon0, lat0),
        )
        # the zone whose central meridian is nearest (a datum on a zone edge matches two)
        infos = [i for i in infos if i.name.startswith("WGS 84 / UTM zone")]
        if not infos:
            raise ValueError(f"no UTM zone found for {lat0}, {lon0}")

        def central(info):
            zone = int("".join(c for c in info.name.split("zone")[-1] if c.isdigit()))
            return abs(((lon0 - (zone * 6 - 183)) + 180) % 360 - 180)

        info = min(infos, key=central)
        self.crs = CRS.from_epsg(int(info.code))
        self.crs_name = info.name
        self.epsg = int(info.code)
        self._to_utm = Transformer.from_crs(CRS.from_epsg(4326), self.crs, always_xy=True)

    def enu_to_geodetic(self, e, n, u=0.0):
        lat, lon, h = geodesy.enu_to_geodetic(
            np.asarray(e, float), np.asarray(n, float), np.asarray(u, float),
            (self.lat0, self.lon0, self.h0),
        )  # fmt: skip
        return np.asarray(lat), np.asarray(lon), np.asarray(h)

    def geodetic_to_utm(self, lat, lon):
        x, y = self._to_utm.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.asarray(x), np.asarray(y)

    def enu_to_utm(self, e, n):
        lat, lon, _ = self.enu_to_geodetic(e, n)
        return self.geodetic_to_utm(lat, lon)


def transducer_positions(pose: dict, lever_t, lever_ref, roll=0.0, pitch=0.0):
    """ENU (x, y) of a transducer and its vertical lever-arm term (N, 3 rotated vector)."""
    d = np.asarray(lever_t, dtype=float) - np.asarray(lever_ref, dtype=float)
    v = rotate(d, pose["yaw"], pitch, roll)
    return pose["x"] + v[:, 0], pose["y"] + v[:, 1], v
