"""A SIMULATED single-beam echo sounder's error model (pure; used by morvarid_sim and by
morvarid_bathy's synthetic surveys, so both draw from the same model).

Design notes: ``docs/design/model.md``, section ``morvarid_model.sounder``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SounderErrors:
    sigma_a: float = 0.03
    sigma_b: float = 0.001
    latency: float = 0.05
    beam_width_deg: float = 8.0
    spike_rate: float = 0.003
    spike_min: float = 0.5
    spike_max: float = 3.0
    double_echo_rate: float = 0.002
    dropout_rate: float = 0.005
    rings: int = 2
    spokes: int = 8

    def validate(self) -> None:
        for k in ("sigma_a", "sigma_b", "latency", "beam_width_deg", "spike_min"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"sounder {k} must be finite and >= 0, got {v}")
        if not self.beam_width_deg < 90:
            raise ValueError("sounder beam_width_deg must be < 90")
        if not self.spike_max >= self.spike_min:
            raise ValueError("sounder spike_max must be >= spike_min")
        rates = (self.spike_rate, self.double_echo_rate, self.dropout_rate)
        if any(not 0 <= r <= 1 for r in rates) or sum(rates) > 1:
            raise ValueError(f"sounder rates must be in [0, 1] and sum to <= 1, got {rates}")
        if self.rings < 0 or self.spokes < 1:
            raise ValueError("sounder rings >= 0 and spokes >= 1")


def shallowest_range(depth_fn, east: float, north: float, draft: float, p: SounderErrors):
    """(shortest slant range from the transducer to the seabed inside the beam cone,
    east, north of the point that returned it)."""
    h = float(depth_fn(east, north)) - draft
    half = math.radians(p.beam_width_deg) / 2.0
    if half <= 0 or p.rings == 0 or h <= 0:
        return h, float(east), float(north)
    # points on rings at angles k/rings * half from the axis, radius at the axis depth
    ang = np.arange(1, p.rings + 1) / p.rings * half
    az = np.arange(p.spokes) * (2 * math.pi / p.spokes)
    rho = (h * np.tan(ang))[:, None] * np.ones(len(az))[None, :]
    e = east + rho * np.cos(az)[None, :]
    n = north + rho * np.sin(az)[None, :]
    hz = np.asarray(depth_fn(e, n), dtype=float) - draft
    slant = np.sqrt(rho * rho + hz * hz)
    k = int(np.argmin(slant))
    if slant.flat[k] >= h:
        return h, float(east), float(north)
    return float(slant.flat[k]), float(e.flat[k]), float(n.flat[k])


def ping(depth_fn, east, north, draft, p: SounderErrors, w: float, rng):
    """(range below the transducer or nan, what happened: ok/dropout/spike/double_echo,
    east, north of the return). ``w``: the ping's standard normal noise draw; ``rng``:
    the gross-error stream."""
    r, er, nr = shallowest_range(depth_fn, east, north, draft, p)
    r += math.sqrt(p.sigma_a**2 + (p.sigma_b * r) ** 2) * w
    u, v, s = rng.random(3)
    if u < p.dropout_rate:
        return math.nan, "dropout", er, nr
    u -= p.dropout_rate
    if u < p.spike_rate:
        size = p.spike_min + v * (p.spike_max - p.spike_min)
        out = r - size if s < 0.75 else r + size
        return (out if out > 0.1 else r + size), "spike", er, nr
    u -= p.spike_rate
    if u < p.double_echo_rate:
        return 2.0 * r + draft, "double_echo", er, nr
    return r, "ok", er, nr
