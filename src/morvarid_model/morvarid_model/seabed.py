"""Seabed depth fields for the simulated echo sounders (depth below the water surface, m).

Design notes: ``docs/design/model.md``, section ``morvarid_model.seabed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class ShelfParams:
    depth0: float = 6.0
    slope_north: float = 0.02
    slope_east: float = 0.0
    relief_amplitude: float = 0.6
    relief_wavelength_min: float = 30.0
    relief_wavelength_max: float = 150.0
    n_relief: int = 5
    min_depth: float = 0.3
    seed: int = 1
    bumps: tuple = ()  # ((east, north, height, sigma), ...): height + shoaler, m

    def validate(self) -> None:
        if not self.min_depth > 0:
            raise ValueError("min_depth must be > 0")
        if self.relief_amplitude < 0:
            raise ValueError("relief_amplitude must be >= 0")
        if not 0 < self.relief_wavelength_min <= self.relief_wavelength_max:
            raise ValueError("need 0 < relief_wavelength_min <= relief_wavelength_max")
        if self.n_relief < 0:
            raise ValueError("n_relief must be >= 0")
        for b in self.bumps:
            if len(b) != 4 or not b[3] > 0:
                raise ValueError(f"bump needs (east, north, height, sigma > 0), got {b}")
        for name in ("depth0", "slope_north", "slope_east"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")


class ShelfSeabed:
    """Sloping shelf with smooth seeded relief (see module docstring)."""

    def __init__(self, params: ShelfParams = ShelfParams()):
        params.validate()
        self.params = params
        rng = np.random.default_rng(params.seed)
        n = params.n_relief
        w = rng.uniform(0.2, 1.0, n)
        w = w / w.sum() if n else w
        lam = rng.uniform(params.relief_wavelength_min, params.relief_wavelength_max, n)
        ang = rng.uniform(0, 2 * math.pi, n)
        k = 2 * math.pi / lam
        self._a = params.relief_amplitude * w
        self._ke = k * np.cos(ang)
        self._kn = k * np.sin(ang)
        self._ph = rng.uniform(0, 2 * math.pi, n)
        self._terms = [
            (float(a), float(ke), float(kn), float(ph))
            for a, ke, kn, ph in zip(self._a, self._ke, self._kn, self._ph, strict=True)
        ]

    def depth(self, east, north):
        """Depth (m, positive down) at ENU (east, north); scalars or arrays."""
        p = self.params
        if np.ndim(east) == 0 and np.ndim(north) == 0:
            e, n = float(east), float(north)
            d = p.depth0 + p.slope_north * n + p.slope_east * e
            for a, ke, kn, ph in self._terms:
                d += a * math.sin(ke * e + kn * n + ph)
            for be, bn, bh, bs in p.bumps:
                d -= bh * math.exp(-((e - be) ** 2 + (n - bn) ** 2) / (2 * bs * bs))
            return d if d > p.min_depth else p.min_depth
        e = np.asarray(east, dtype=float)
        n = np.asarray(north, dtype=float)
        d = p.depth0 + p.slope_north * n + p.slope_east * e
        for a, ke, kn, ph in self._terms:
            d = d + a * np.sin(ke * e + kn * n + ph)
        for be, bn, bh, bs in p.bumps:
            d = d - bh * np.exp(-((e - be) ** 2 + (n - bn) ** 2) / (2 * bs * bs))
        return np.maximum(d, p.min_depth)


class GridSeabed:
    """Depth grid with bilinear interpolation (see module docstring)."""

    def __init__(
        self,
        depths,
        east0: float = 0.0,
        north0: float = 0.0,
        spacing: float = 1.0,
        min_depth: float = 0.3,
    ):
        d = np.asarray(depths, dtype=float)
        if d.ndim != 2 or d.shape[0] < 2 or d.shape[1] < 2:
            raise ValueError(f"depth grid must be 2-D and at least 2x2, got shape {d.shape}")
        if not np.all(np.isfinite(d)):
            raise ValueError("depth grid has non-finite values")
        if not spacing > 0:
            raise ValueError("grid spacing must be > 0")
        self.depths = d
        self.east0, self.north0, self.spacing = float(east0), float(north0), float(spacing)
        self.min_depth = float(min_depth)

    @classmethod
    def from_file(
        cls, path, east0: float = 0.0, north0: float = 0.0, spacing: float = 1.0, **kw
    ) -> GridSeabed:
        """Load a ``.npy`` or ``.csv`` depth grid (rows along North, columns along East)."""
        path = Path(path)
        if path.suffix == ".npy":
            d = np.load(path, allow_pickle=False)
        elif path.suffix in (".csv", ".txt"):
            d = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
        else:
            raise ValueError(f"seabed grid must be .npy or .csv, got {path}")
        return cls(d, east0, north0, spacing, **kw)

    def depth(self, east, north):
        """Bilinear depth at (east, north); the nearest edge value outside the grid."""
        scalar = np.ndim(east) == 0 and np.ndim(north) == 0
        ni, nj = self.depths.shape
        fj = np.clip((np.asarray(east, dtype=float) - self.east0) / self.spacing, 0, nj - 1)
        fi = np.clip((np.asarray(north, dtype=float) - self.north0) / self.spacing, 0, ni - 1)
        j0 = np.minimum(np.floor(fj).astype(int), nj - 2)
        i0 = np.minimum(np.floor(fi).astype(int), ni - 2)
        tj, ti = fj - j0, fi - i0
        g = self.depths
        d = (
            g[i0, j0] * (1 - ti) * (1 - tj)
            + g[i0, j0 + 1] * (1 - ti) * tj
            + g[i0 + 1, j0] * ti * (1 - tj)
            + g[i0 + 1, j0 + 1] * ti * tj
        )
        d = np.maximum(d, self.min_depth)
        return float(d) if scalar else d


def make_seabed(grid_file: str = "", east0=0.0, north0=0.0, spacing=1.0, shelf=ShelfParams()):
    """A ``GridSeabed`` from ``grid_file`` when given, else the default ``ShelfSeabed``."""
    if grid_file:
        return GridSeabed.from_file(grid_file, east0, north0, spacing)
    return ShelfSeabed(shelf)
