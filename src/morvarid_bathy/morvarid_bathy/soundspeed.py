"""Sound speed in the water column and the depth it gives a sounder's travel time.

A single-beam sounder converts the two-way travel time T with its set speed c_set:
``raw = c_set T / 2``. The true depth below the transducer D satisfies
``integral_0^D dz / c(z) = T / 2 = raw / c_set``. With a uniform column that is
``D = raw * c_mean / c_set``; with a profile, D follows from the cumulative one-way
travel time of the profile (``depth_from_profile``), which is the harmonic mean of
c(z) over the column. Sound speed from temperature and salinity is TEOS-10's
(``gsw``, the Gibbs SeaWater toolbox): absolute salinity from practical salinity,
conservative temperature from the in-situ temperature, then ``gsw.sound_speed`` at
the pressure of the column's middle.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import gsw
import numpy as np


def sound_speed_ts(temperature_c, salinity_psu, depth_m, lat: float, lon: float) -> np.ndarray:
    """TEOS-10 sound speed (m/s) at in-situ temperature, practical salinity and depth."""
    t = np.asarray(temperature_c, dtype=float)
    z = np.asarray(depth_m, dtype=float)
    p = gsw.p_from_z(-np.maximum(z, 0.0), lat)
    sa = gsw.SA_from_SP(np.asarray(salinity_psu, dtype=float), p, lon, lat)
    ct = gsw.CT_from_t(sa, t, p)
    return np.asarray(gsw.sound_speed(sa, ct, p), dtype=float)


def uniform_column_speed(temperature_c, salinity_psu, raw_depth, lat: float, lon: float):
    """Mean sound speed of a column of uniform temperature and salinity down to
    ``raw_depth`` (m, evaluated at the middle of the column: the pressure effect is
    linear to well under 1 cm/s over a shallow column)."""
    return sound_speed_ts(temperature_c, salinity_psu, 0.5 * np.asarray(raw_depth), lat, lon)


def dc_dt(temperature_c, salinity_psu, lat: float, lon: float) -> np.ndarray:
    """Sensitivity of the sound speed to temperature, m/s per deg C (central difference)."""
    t = np.asarray(temperature_c, dtype=float)
    hi = sound_speed_ts(t + 0.05, salinity_psu, 1.0, lat, lon)
    lo = sound_speed_ts(t - 0.05, salinity_psu, 1.0, lat, lon)
    return (hi - lo) / 0.1


class ProfileError(ValueError):
    pass


@dataclass(frozen=True)
class SoundSpeedProfile:
    """A sound-speed cast: depth below the surface (m, increasing) and speed (m/s)."""

    depth: np.ndarray
    speed: np.ndarray
    source: str = ""

    def __post_init__(self):
        d, c = np.asarray(self.depth, float), np.asarray(self.speed, float)
        if d.ndim != 1 or d.shape != c.shape or len(d) < 1:
            raise ProfileError(f"{self.source}: a profile needs depth and speed columns")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(c))):
            raise ProfileError(f"{self.source}: non-finite values")
        if np.any(np.diff(d) <= 0):
            raise ProfileError(f"{self.source}: depths must increase")
        if np.any((c < 1300) | (c > 1700)):
            raise ProfileError(f"{self.source}: sound speed outside 1300-1700 m/s")

    @classmethod
    def read_csv(cls, path) -> SoundSpeedProfile:
        """CSV with a header ``depth_m,sound_speed_mps`` (comment lines start with #)."""
        p = Path(path)
        try:
            lines = [
                ln for ln in p.read_text().splitlines() if ln.strip() and not ln.startswith("#")
            ]
        except OSError as exc:
            raise ProfileError(f"{p}: cannot read the sound-speed profile ({exc})") from exc
        rows = list(csv.DictReader(lines))
        try:
            d = [float(r["depth_m"]) for r in rows]
            c = [float(r["sound_speed_mps"]) for r in rows]
        except (KeyError, TypeError, ValueError) as exc:
            raise ProfileError(f"{p}: need columns depth_m,sound_speed_mps ({exc})") from exc
        return cls(np.asarray(d), np.asarray(c), str(p))

    def speed_at(self, z) -> np.ndarray:
        """Speed at depth z (held constant above the first and below the last sample)."""
        return np.interp(z, self.depth, self.speed)

    def _grid(self, z0: float, zmax: float):
        knots = np.concatenate([[z0], self.depth[(self.depth > z0) & (self.depth < zmax)], [zmax]])
        c = self.speed_at(knots)
        # one-way time through each piece of the piecewise-linear c(z): exact integral
        dz = np.diff(knots)
        c0, c1 = c[:-1], c[1:]
        with np.errstate(divide="ignore", invalid="ignore"):
            piece = np.where(np.abs(c1 - c0) > 1e-9, dz * np.log(c1 / c0) / (c1 - c0), dz / c0)
        return knots, np.concatenate([[0.0], np.cumsum(piece)])

    def depth_from_raw(
        self, raw, set_speed, transducer_depth: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """True depth below the transducer for raw sounder depths ``raw`` (m, converted
        with ``set_speed``) from a transducer ``transducer_depth`` below the surface;
        and the harmonic-mean speed of each column."""
        raw = np.asarray(raw, dtype=float)
        tau = raw / np.asarray(set_speed, dtype=float)  # one-way time, s
        zmax = transducer_depth + 2.0 * float(np.nanmax(raw, initial=1.0)) + 10.0
        knots, cum = self._grid(transducer_depth, zmax)
        below = np.interp(tau, cum, knots) - transducer_depth
        with np.errstate(divide="ignore", invalid="ignore"):
            c_mean = np.where(tau > 0, below / tau, self.speed_at(transducer_depth))
        return below, c_mean
