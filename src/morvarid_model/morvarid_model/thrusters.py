"""Twin electric thrusters: deadband, per-side gain error, saturation and first-order lag.

The paper's boat has two fixed variable-speed thrusters (no rudder); the simulation
limits each to 150 N (``max_thrust``) and the boat later got motors of about 400 N
(``THRUSTERS_400N``). Reverse thrust of a propeller is weaker than forward thrust, so
the negative limit is ``reverse_ratio * max_thrust``.

Design notes: ``docs/design/model.md``, section ``morvarid_model.thrusters``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace


@dataclass(frozen=True)
class ThrusterParams:
    """Thruster limits and imperfections (SI: N, s, rad)."""

    max_thrust: float = 150.0
    reverse_ratio: float = 0.5
    time_constant: float = 0.3
    deadband: float = 0.0
    misalignment: float = 0.0
    gain_port: float = 1.0
    gain_stbd: float = 1.0

    def validate(self) -> None:
        if not self.max_thrust > 0:
            raise ValueError(f"max_thrust must be > 0, got {self.max_thrust}")
        if not 0.0 <= self.reverse_ratio <= 1.0:
            raise ValueError(f"reverse_ratio must be in [0, 1], got {self.reverse_ratio}")
        if not self.time_constant >= 0:
            raise ValueError(f"time_constant must be >= 0, got {self.time_constant}")
        if not self.deadband >= 0:
            raise ValueError(f"deadband must be >= 0, got {self.deadband}")
        if not abs(self.misalignment) < math.pi / 2:
            raise ValueError(f"misalignment must be within +-pi/2 rad, got {self.misalignment}")
        for name in ("gain_port", "gain_stbd"):
            g = getattr(self, name)
            if not (math.isfinite(g) and g >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {g}")

    @property
    def min_thrust(self) -> float:
        """The most negative (reverse) thrust, N."""
        return -self.reverse_ratio * self.max_thrust


THRUSTERS_150N = ThrusterParams()
"""The paper's simulation limit: 150 N per side."""
THRUSTERS_400N = replace(THRUSTERS_150N, max_thrust=400.0)
"""The motors fitted after the first lake trial: about 400 N per side."""
THRUSTER_PRESETS = {"150N": THRUSTERS_150N, "400N": THRUSTERS_400N}


class Thrusters:
    """State of the two thrusters (actual thrust per side)."""

    def __init__(self, params: ThrusterParams = THRUSTERS_150N):
        params.validate()
        self.params = params
        self._lo = params.min_thrust
        self._hi = params.max_thrust
        self._cache_dt = None
        self._a = 0.0  # e^{-dt/tc}
        self._b = 0.0  # mean-over-step weight of (T0 - T*): tc/dt (1 - a)
        self.bad_commands = 0
        # the last (commands, target) pair: the commands are held over many steps (the
        # EKF and the simulator step at 50-100 Hz, commands change at 10-20 Hz). A NaN
        # command never equals itself, so it is shaped (and counted) on every step.
        self._last_cmd = (math.nan, math.nan)
        self._last_target = (0.0, 0.0)
        self.reset()

    def reset(self, t_port: float = 0.0, t_stbd: float = 0.0) -> None:
        """Set the actual thrusts (default: both stopped)."""
        self.t_port = float(t_port)
        self.t_stbd = float(t_stbd)
        self.mean_port = self.t_port
        self.mean_stbd = self.t_stbd

    def target(self, cmd_port: float, cmd_stbd: float) -> tuple[float, float]:
        """Deadbanded, gain-scaled, saturated thrust the lag tends to (T*), N."""
        p = self.params
        return (
            self._shape(cmd_port, p.gain_port),
            self._shape(cmd_stbd, p.gain_stbd),
        )

    def _shape(self, c: float, gain: float) -> float:
        if not math.isfinite(c):
            self.bad_commands += 1
            return 0.0
        if abs(c) < self.params.deadband:
            return 0.0
        c *= gain
        if c > self._hi:
            return self._hi
        if c < self._lo:
            return self._lo
        return c

    def _coeffs(self, dt: float) -> None:
        tc = self.params.time_constant
        if tc <= 0.0 or dt <= 0.0:
            self._a, self._b = 0.0, 0.0
        else:
            self._a = math.exp(-dt / tc)
            self._b = tc / dt * (1.0 - self._a)
        self._cache_dt = dt

    def step(self, cmd_port: float, cmd_stbd: float, dt: float) -> tuple[float, float]:
        """Advance the lag by ``dt`` with the commands held; return the new (T_port, T_stbd).

        ``mean_port``/``mean_stbd`` then hold the exact average thrust over the step
        (T* + (T0 - T*) tc/dt (1 - e^{-dt/tc})), which the hull simulator applies as the
        step's constant force.
        """
        # dt from time differences jitters in its last bits (the EKF's steps): reuse the
        # coefficients within a relative 1e-12, far below any effect on the thrust
        cached = self._cache_dt
        if cached is None or abs(dt - cached) > 1e-12 * abs(cached):
            self._coeffs(dt)
        if cmd_port == self._last_cmd[0] and cmd_stbd == self._last_cmd[1]:
            tp, ts = self._last_target
        else:
            tp, ts = self._last_target = self.target(cmd_port, cmd_stbd)
            self._last_cmd = (cmd_port, cmd_stbd)
        a, b = self._a, self._b
        dp, ds = self.t_port - tp, self.t_stbd - ts
        self.mean_port = tp + dp * b
        self.mean_stbd = ts + ds * b
        self.t_port = tp + dp * a
        self.t_stbd = ts + ds * a
        return self.t_port, self.t_stbd
