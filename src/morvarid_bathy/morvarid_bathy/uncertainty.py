"""Total propagated uncertainty of each sounding, at 95 % as IHO S-44 defines it.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.uncertainty``.
"""

from __future__ import annotations

import numpy as np

from . import s44


def sounder_sigma(depth, a: float, b: float):
    d = np.asarray(depth, dtype=float)
    return np.sqrt(a * a + (b * d) ** 2)


def vertical_sigma(depth, *, a, b, sigma_c, c, draft, squat, heave, water_level):
    """1-sigma vertical uncertainty and its parts (dict of arrays)."""
    d = np.asarray(depth, dtype=float)
    parts = {
        "sounder": sounder_sigma(d, a, b),
        "sound_speed": d * np.asarray(sigma_c, float) / np.asarray(c, float),
        "draft": np.full(d.shape, float(draft)),
        "squat": np.full(d.shape, float(squat)),
        "heave": np.full(d.shape, float(heave)),
        "water_level": np.full(d.shape, float(water_level)),
    }
    total = np.sqrt(sum(p * p for p in parts.values()))
    return total, parts


def position_sigma(var_x, var_y, cov_xy, fallback: float):
    """1-sigma per axis from a 2x2 covariance: sqrt of its larger eigenvalue."""
    vx = np.asarray(var_x, dtype=float)
    vy = np.asarray(var_y, dtype=float)
    cxy = np.nan_to_num(np.asarray(cov_xy, dtype=float), nan=0.0)
    half_tr = 0.5 * (vx + vy)
    lam = half_tr + np.sqrt(np.maximum(0.25 * (vx - vy) ** 2 + cxy * cxy, 0.0))
    ok = np.isfinite(lam) & (lam > 0)
    return np.where(ok, np.sqrt(np.where(ok, lam, 0.0)), fallback)


def horizontal_sigma(*, var_x, var_y, cov_xy, fallback, yaw, lever_x, lever_y, sigma_yaw,
                     lever_sigma, speed, sigma_latency):  # fmt: skip
    """1-sigma horizontal uncertainty (sqrt of the larger eigenvalue of the summed 2x2
    covariance) and its parts (1 sigma each). ``lever_x/y``: the body-frame horizontal
    lever arm from the odometry's point to the transducer."""
    vx = np.asarray(var_x, dtype=float)
    vy = np.asarray(var_y, dtype=float)
    cxy = np.nan_to_num(np.asarray(cov_xy, dtype=float), nan=0.0)
    have = np.isfinite(vx) & np.isfinite(vy) & (vx + vy > 0)
    vx = np.where(have, vx, fallback**2)
    vy = np.where(have, vy, fallback**2)
    cxy = np.where(have, cxy, 0.0)
    yaw = np.asarray(yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    hx = -s * lever_x - c * lever_y  # d(R(yaw) lever)/d yaw
    hy = c * lever_x - s * lever_y
    vyaw = np.asarray(sigma_yaw, dtype=float) ** 2
    vlat = (np.nan_to_num(np.asarray(speed, float), nan=0.0) * float(sigma_latency)) ** 2
    vlev = float(lever_sigma) ** 2
    sxx = vx + vyaw * hx * hx + vlat * c * c + vlev
    syy = vy + vyaw * hy * hy + vlat * s * s + vlev
    sxy = cxy + vyaw * hx * hy + vlat * c * s
    lam = 0.5 * (sxx + syy) + np.sqrt(np.maximum(0.25 * (sxx - syy) ** 2 + sxy * sxy, 0.0))
    shape = np.broadcast(sxx, syy).shape
    parts = {
        "position": np.broadcast_to(position_sigma(vx, vy, cxy, fallback), shape),
        "heading": np.broadcast_to(np.sqrt(vyaw) * float(np.hypot(lever_x, lever_y)), shape),
        "latency": np.broadcast_to(np.sqrt(vlat), shape),
        "lever_arm": np.full(shape, float(lever_sigma)),
    }
    return np.sqrt(lam), parts


def tvu95(sigma_v):
    return s44.vertical_95(sigma_v)


def thu95(sigma_h):
    return s44.horizontal_95(sigma_h)
