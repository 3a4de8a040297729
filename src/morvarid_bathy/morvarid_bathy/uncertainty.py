"""Total propagated uncertainty of each sounding, at 95 % as IHO S-44 defines it.

Vertical (1 sigma, independent parts added in quadrature):

- sounder: sqrt(a^2 + (b D)^2), the transducer's ``sigma_a``/``sigma_b``;
- sound speed: D sigma_c / c, with sigma_c the a-priori ``sigma_sound_speed`` and, with
  the MTW source, the temperature's own sigma times dc/dT;
- draft, squat, heave: the budget's a-priori values; water level: its own sigma.

Horizontal (1 sigma per axis):

- position: the EKF's pose covariance (the larger eigenvalue of its x/y block, so an
  elongated error ellipse is not averaged away); the budget's value when none;
- heading: |horizontal lever arm| sigma_yaw (the EKF's yaw variance, else the budget);
- lever-arm measurement: the budget's value;
- latency: speed sigma_latency;
- footprint: the shallowest return lies anywhere in the beam's footprint of radius
  D tan(beam/2); uniform over a disc that is r/2 per axis.

TVU = 1.96 sigma_v and THU = 2.45 sigma_h (``s44``).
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


def horizontal_sigma(depth, *, pos_sigma, lever_horizontal, sigma_yaw, lever_sigma, speed,
                     sigma_latency, beam_width_deg):  # fmt: skip
    d = np.asarray(depth, dtype=float)
    r = np.maximum(d, 0.0) * np.tan(np.radians(beam_width_deg) / 2.0)
    parts = {
        "position": np.asarray(pos_sigma, float),
        "heading": float(lever_horizontal) * np.asarray(sigma_yaw, float),
        "lever_arm": np.full(d.shape, float(lever_sigma)),
        "latency": np.nan_to_num(np.asarray(speed, float), nan=0.0) * float(sigma_latency),
        "footprint": r / 2.0,
    }
    total = np.sqrt(sum(np.broadcast_to(p, d.shape) ** 2 for p in parts.values()))
    return total, parts


def tvu95(sigma_v):
    return s44.vertical_95(sigma_v)


def thu95(sigma_h):
    return s44.horizontal_95(sigma_h)
