"""Environment of the simulated hull: water current, wind gusts, waves, water temperature.

Everything here is a pure, seeded function of time, so a trajectory depends only on the
parameters and the seed, never on the order or rate of the calls (the same ``t`` gives
the same value from any caller).

Design notes: ``docs/design/model.md``, section ``morvarid_model.environment``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnvironmentParams:
    """Current, disturbance bounds and water temperature (SI, ENU, degrees Celsius)."""

    current_east: float = 0.0
    current_north: float = 0.0
    current_var_amplitude: float = 0.0
    current_var_period: float = 1800.0
    gust_force: float = 0.0
    gust_moment: float = 0.0
    gust_period_min: float = 5.0
    gust_period_max: float = 60.0
    wave_force: float = 0.0
    wave_moment: float = 0.0
    wave_period_min: float = 2.0
    wave_period_max: float = 6.0
    n_components: int = 4
    water_temp: float = 20.0
    water_temp_amplitude: float = 0.0
    water_temp_period: float = 86400.0
    seed: int = 0

    def validate(self) -> None:
        for name in (
            "current_var_amplitude",
            "gust_force",
            "gust_moment",
            "wave_force",
            "wave_moment",
            "water_temp_amplitude",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"environment {name} must be finite and >= 0, got {v}")
        for name in ("current_east", "current_north", "water_temp"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"environment {name} must be finite")
        for name in ("current_var_period", "water_temp_period"):
            if not getattr(self, name) > 0:
                raise ValueError(f"environment {name} must be > 0")
        if not 0 < self.gust_period_min <= self.gust_period_max:
            raise ValueError("need 0 < gust_period_min <= gust_period_max")
        if not 0 < self.wave_period_min <= self.wave_period_max:
            raise ValueError("need 0 < wave_period_min <= wave_period_max")
        if self.n_components < 1:
            raise ValueError("n_components must be >= 1")

    @property
    def disturbed(self) -> bool:
        """True when tau_w is not identically zero."""
        return (self.gust_force + self.gust_moment + self.wave_force + self.wave_moment) > 0

    @property
    def current_varies(self) -> bool:
        return self.current_var_amplitude > 0


CALM = EnvironmentParams()


class Environment:
    """Seeded, stateless-in-time environment: ``current(t)``, ``tau_w(t)``, temperature."""

    def __init__(self, params: EnvironmentParams = CALM):
        params.validate()
        self.params = params
        rng = np.random.default_rng(params.seed)
        n = params.n_components
        p = params
        self._cw = 2.0 * math.pi / p.current_var_period
        self._cphase = tuple(float(x) for x in rng.uniform(0, 2 * math.pi, 2))
        self._tphase = float(rng.uniform(0, 2 * math.pi))
        # per axis (X, Y, N): list of (amplitude, omega, phase) for gusts + waves
        comps: list[list[tuple[float, float, float]]] = []
        for axis in range(3):
            gust_bound = p.gust_moment if axis == 2 else p.gust_force
            wave_bound = p.wave_moment if axis == 2 else p.wave_force
            axis_comps = []
            for bound, pmin, pmax in (
                (gust_bound, p.gust_period_min, p.gust_period_max),
                (wave_bound, p.wave_period_min, p.wave_period_max),
            ):
                # draw unconditionally so the streams do not depend on which bounds are 0
                w = rng.uniform(0.2, 1.0, n)
                w = w / w.sum()
                periods = rng.uniform(pmin, pmax, n)
                phases = rng.uniform(0, 2 * math.pi, n)
                if bound > 0:
                    axis_comps += [
                        (float(bound * wk), 2 * math.pi / float(tk), float(ph))
                        for wk, tk, ph in zip(w, periods, phases, strict=True)
                    ]
            comps.append(axis_comps)
        self._comps = comps
        self.calm = not p.disturbed
        self.steady_current = not p.current_varies

    # Fast scalar forms (tuples of floats) used by the simulator's inner loop.
    def current_tuple(self, t: float) -> tuple[float, float]:
        p = self.params
        if self.steady_current:
            return p.current_east, p.current_north
        a = p.current_var_amplitude
        wt = self._cw * t
        return (
            p.current_east + a * math.sin(wt + self._cphase[0]),
            p.current_north + a * math.sin(wt + self._cphase[1]),
        )

    def tau_w_tuple(self, t: float) -> tuple[float, float, float]:
        if self.calm:
            return 0.0, 0.0, 0.0
        sin = math.sin
        out = [0.0, 0.0, 0.0]
        for axis, comps in enumerate(self._comps):
            s = 0.0
            for a, w, ph in comps:
                s += a * sin(w * t + ph)
            out[axis] = s
        return out[0], out[1], out[2]

    def current(self, t: float) -> np.ndarray:
        """Water velocity over ground at time t, ENU (m/s), shape (2,)."""
        return np.array(self.current_tuple(t))

    def tau_w(self, t: float) -> np.ndarray:
        """Bounded environmental force/moment [X, Y, N] in the body frame at t, shape (3,)."""
        return np.array(self.tau_w_tuple(t))

    def tau_w_bound(self) -> np.ndarray:
        """Per-axis bound of |tau_w| (N, N, N m)."""
        p = self.params
        return np.array(
            [
                p.gust_force + p.wave_force,
                p.gust_force + p.wave_force,
                p.gust_moment + p.wave_moment,
            ]
        )

    def water_temperature(self, t: float) -> float:
        """Water temperature (deg C) at time t."""
        p = self.params
        if p.water_temp_amplitude == 0:
            return p.water_temp
        return p.water_temp + p.water_temp_amplitude * math.sin(
            2 * math.pi * t / p.water_temp_period + self._tphase
        )
