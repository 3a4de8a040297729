"""Differential-thrust mixer: wrench (tau_u, tau_r) -> (T_port, T_stbd), pure.

Eq 4 inverted (``morvarid_model.dynamics.tau_to_thrust``), then, in order: saturation
with yaw priority, the paper's minimum-thrust deadband, a slew-rate limit on increases,
and a watchdog that zeroes both sides.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.mixer``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common.config import param
from morvarid_model.dynamics import tau_to_thrust
from morvarid_model.params import HullParams, resolve_hull


def _slew(target: float, previous: float, step: float) -> float:
    """Limit a rise in |thrust| to ``step``; decreases toward zero are immediate."""
    if target * previous < 0.0:  # a reversal passes through zero at once
        previous = 0.0
    if abs(target) <= abs(previous):
        return target
    return previous + math.copysign(min(abs(target) - abs(previous), step), target)


@dataclass(frozen=True)
class MixerConfig:
    hull: str = param("morvarid", "hull model (thruster separation B)")
    max_thrust: float = param(150.0, "N, forward thrust limit per side")
    reverse_limit: float = param(75.0, "N, reverse thrust limit per side (magnitude)")
    yaw_priority: bool = param(True, "keep the yaw moment when saturated, give up surge")
    min_thrust_fraction: float = param(
        0.0, "deadband: |T| below this fraction of max_thrust -> 0 (the paper: 0.2)"
    )
    slew_rate: float = param(300.0, "N/s per side, 0 = no limit")
    watchdog_timeout: float = param(0.5, "s without a command before zero thrust and ERROR")
    rate: float = param(20.0, "Hz, output rate (node)")

    def validate(self) -> None:
        resolve_hull(self.hull)  # a named hull or a hull .yaml file (ValueError if neither)
        if not (math.isfinite(self.max_thrust) and self.max_thrust > 0):
            raise ValueError(f"max_thrust must be > 0, got {self.max_thrust}")
        if not (math.isfinite(self.reverse_limit) and self.reverse_limit >= 0):
            raise ValueError(f"reverse_limit must be >= 0, got {self.reverse_limit}")
        if not 0.0 <= self.min_thrust_fraction < 1.0:
            raise ValueError(
                f"min_thrust_fraction must be in [0, 1), got {self.min_thrust_fraction}"
            )
        if not (math.isfinite(self.slew_rate) and self.slew_rate >= 0):
            raise ValueError(f"slew_rate must be >= 0, got {self.slew_rate}")
        if not (math.isfinite(self.watchdog_timeout) and self.watchdog_timeout > 0):
            raise ValueError(f"watchdog_timeout must be > 0, got {self.watchdog_timeout}")
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate must be > 0, got {self.rate}")


def allocate(
    tau_u: float,
    tau_r: float,
    hull: HullParams,
    max_thrust: float,
    reverse_limit: float,
    yaw_priority: bool = True,
) -> tuple[float, float, bool]:
    """Invert eq 4 and saturate: (T_port, T_stbd, saturated)."""
    tp, ts = tau_to_thrust(tau_u, tau_r, hull)
    lo, hi = -reverse_limit, max_thrust
    if lo <= tp <= hi and lo <= ts <= hi:
        return tp, ts, False
    if not yaw_priority:
        return min(max(tp, lo), hi), min(max(ts, lo), hi), True
    diff = ts - tp
    span = hi - lo
    if abs(diff) >= span:
        diff = math.copysign(span, diff)
        mid = 0.5 * (lo + hi)
    else:
        mid = 0.5 * (tp + ts)
        mid = min(max(mid, lo + 0.5 * abs(diff)), hi - 0.5 * abs(diff))
    return mid - 0.5 * diff, mid + 0.5 * diff, True


class Mixer:
    """Stateful mixer: ``command()`` on each wrench, ``update(t)`` for the output."""

    def __init__(self, config: MixerConfig | None = None, hull: HullParams | None = None):
        self.cfg = config or MixerConfig()
        self.cfg.validate()
        self.hull = hull or resolve_hull(self.cfg.hull)
        self.deadband = self.cfg.min_thrust_fraction * self.cfg.max_thrust
        self._cmd: tuple[float, float] | None = None
        self._t_cmd: float | None = None
        self._t_out: float | None = None
        self.output = (0.0, 0.0)
        self.tripped = False
        self.commands = 0
        self.rejected = 0
        self.saturated = 0
        self.trips = 0
        self.last_saturated = False
        self.last_rejected = False

    def command(self, tau_u: float, tau_r: float, t: float) -> bool:
        """Take a wrench received at time ``t`` (s); False (and counted) if not finite."""
        if not (math.isfinite(tau_u) and math.isfinite(tau_r) and math.isfinite(t)):
            self.rejected += 1
            self.last_rejected = True
            return False
        self.last_rejected = False
        self._cmd = (float(tau_u), float(tau_r))
        self._t_cmd = float(t)
        self.commands += 1
        if self.tripped:
            self.tripped = False  # a fresh command after the trip: resume
        return True

    def watchdog_expired(self, t: float) -> bool:
        return self._t_cmd is None or (t - self._t_cmd) > self.cfg.watchdog_timeout

    def update(self, t: float) -> tuple[float, float]:
        """The thrust pair at time ``t`` (N)."""
        c = self.cfg
        if self._t_cmd is not None and (t - self._t_cmd) > c.watchdog_timeout:
            if not self.tripped:
                self.tripped = True
                self.trips += 1
            self._cmd = None
        if self._cmd is None:
            self.output = (0.0, 0.0)
            self._t_out = t
            self.last_saturated = False
            return self.output
        tp, ts, sat = allocate(
            self._cmd[0], self._cmd[1], self.hull, c.max_thrust, c.reverse_limit, c.yaw_priority
        )
        self.last_saturated = sat
        if sat:
            self.saturated += 1
        if self.deadband > 0:
            tp = 0.0 if abs(tp) < self.deadband else tp
            ts = 0.0 if abs(ts) < self.deadband else ts
        if c.slew_rate > 0 and self._t_out is not None:
            step = c.slew_rate * max(0.0, t - self._t_out)
            p0, s0 = self.output
            tp = _slew(tp, p0, step)
            ts = _slew(ts, s0, step)
        self._t_out = t
        self.output = (tp, ts)
        return self.output

    def status(self) -> tuple[str, str, dict]:
        """(level, message, values) for diagnostics: level 'ok' | 'warn' | 'error'."""
        values = {
            "commands": self.commands,
            "rejected": self.rejected,
            "saturated_updates": self.saturated,
            "watchdog_trips": self.trips,
            "thrust_port": round(self.output[0], 2),
            "thrust_stbd": round(self.output[1], 2),
        }
        if self.tripped:
            return "error", "watchdog: no wrench command, thrust zero", values
        if self._t_cmd is None:
            return "warn", "waiting for the first wrench command", values
        if self.last_rejected:
            return "warn", "the last command was not finite (refused)", values
        return "ok", "ok", values
