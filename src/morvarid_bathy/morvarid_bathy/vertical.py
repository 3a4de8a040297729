"""Depth below the transducer, and the vertical chain down to the chart datum.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.vertical``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def below_transducer(published, published_offset):
    """Depth below the transducer from a published depth and the offset added to it."""
    return np.asarray(published, dtype=float) - np.asarray(published_offset, dtype=float)


def nmea_depth(kind: str, depth: float, offset: float | None = None) -> dict[str, float]:
    """What an NMEA depth sentence says: ``below_transducer`` always, and
    ``below_surface`` (DPT with offset >= 0) or ``below_keel`` (DPT with offset < 0)."""
    kind = kind.upper()
    if kind not in ("DBT", "DPT"):
        raise ValueError(f"not a depth sentence: {kind}")
    if not depth >= 0:
        raise ValueError(f"depth below the transducer must be >= 0, got {depth}")
    out = {"below_transducer": float(depth)}
    if kind == "DPT" and offset is not None:
        if offset >= 0:
            out["below_surface"] = float(depth + offset)
        else:
            out["below_keel"] = float(depth + offset)
    return out


def squat(speed, speeds, values):
    """Transducer sinkage (m, + down) at ``speed`` from the table (held at its ends)."""
    s = np.asarray(speed, dtype=float)
    out = np.interp(np.nan_to_num(s, nan=0.0), np.asarray(speeds, float), np.asarray(values, float))
    return np.where(np.isfinite(s), out, np.interp(0.0, speeds, values))


def induced_heave(lever_z: float, rotated_lever_z):
    """How much deeper (m, + down) roll and pitch put the transducer than at rest:
    ``l_z - (R l)_z`` for its lever arm l from the base_link origin."""
    return float(lever_z) - np.asarray(rotated_lever_z, dtype=float)


class WaterLevelError(ValueError):
    pass


class WaterLevel:
    """Height of the water surface above the chart datum: a constant or a gauge series."""

    def __init__(self, constant: float = 0.0, t=None, level=None, source: str = "constant"):
        self.constant = float(constant)
        self.source = source
        if t is not None:
            t = np.asarray(t, dtype=float)
            level = np.asarray(level, dtype=float)
            if t.ndim != 1 or t.shape != level.shape or len(t) < 2:
                raise WaterLevelError(f"{source}: a gauge series needs >= 2 (time, level) rows")
            if np.any(np.diff(t) <= 0):
                raise WaterLevelError(f"{source}: gauge times must increase")
            if not np.all(np.isfinite(level)):
                raise WaterLevelError(f"{source}: non-finite gauge levels")
        self.t, self.level = t, level

    @classmethod
    def read_csv(cls, path) -> WaterLevel:
        """CSV with header ``time_s,level_m`` (time on the bag's clock, level above the
        chart datum); lines starting with # are comments."""
        p = Path(path)
        try:
            lines = [
                ln for ln in p.read_text().splitlines() if ln.strip() and not ln.startswith("#")
            ]
        except OSError as exc:
            raise WaterLevelError(f"{p}: cannot read the gauge file ({exc})") from exc
        try:
            rows = list(csv.DictReader(lines))
            t = [float(r["time_s"]) for r in rows]
            lv = [float(r["level_m"]) for r in rows]
        except (KeyError, TypeError, ValueError) as exc:
            raise WaterLevelError(f"{p}: need columns time_s,level_m ({exc})") from exc
        return cls(t=t, level=lv, source=str(p))

    def at(self, t) -> np.ndarray:
        """Level at times ``t``; nan outside the gauge series (never extrapolated)."""
        t = np.asarray(t, dtype=float)
        if self.t is None:
            return np.full(t.shape, self.constant)
        out = np.interp(t, self.t, self.level)
        return np.where((t >= self.t[0]) & (t <= self.t[-1]), out, np.nan)


def reduce(below_transducer_corrected, draft, squat_m, heave_up, induced, water_level):
    """(depth below the water surface, depth below the chart datum)."""
    z_ws = (
        np.asarray(below_transducer_corrected, float)
        + draft
        + np.asarray(squat_m, float)
        - np.asarray(heave_up, float)
        + np.asarray(induced, float)
    )
    return z_ws, z_ws - np.asarray(water_level, float)
