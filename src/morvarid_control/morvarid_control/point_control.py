"""Point stabilisation of the twin-thruster hull: go to a point, then keep station there.

Used by the mode arbiter for its ``hold`` (station keeping where the failsafe or the
office's pause found the boat) and ``return`` (go back to the start point, then hold)
modes. Pure numpy/math, no rclpy: explicit state in, wrench out.

Design notes: ``docs/design/control.md``, section ``morvarid_control.point_control``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common.angles import wrap_pi
from morvarid_common.config import param
from morvarid_model.dynamics import tau_to_thrust
from morvarid_model.params import MORVARID, HullParams


@dataclass(frozen=True)
class PointControlConfig:
    """Gains and limits of the go-to-point / station-keeping controller (SI)."""

    radius: float = param(3.0, "m: hold radius; inside it the boat creeps onto the point")
    max_speed: float = param(1.0, "m/s: surge speed when going to a distant point")
    reverse_speed: float = param(0.2, "m/s: largest astern speed inside the hold radius")
    approach_gain: float = param(0.15, "1/s: surge speed per metre to the point (slow-down)")
    heading_gain: float = param(0.6, "1/s: desired yaw rate per rad of heading error")
    max_yaw_rate: float = param(0.3, "rad/s: largest desired yaw rate")
    speed_gain: float = param(0.5, "1/s: bandwidth of the surge speed loop")
    yaw_rate_gain: float = param(1.5, "1/s: bandwidth of the yaw-rate loop")
    standoff: float = param(1.5, "m: station-keeping distance behind the point, bow towards it")
    heading_deadzone: float = param(0.5, "m: nearer than this the heading is held, not aimed")
    max_thrust: float = param(150.0, "N: forward limit of each thruster")
    reverse_ratio: float = param(0.5, "astern limit of each thruster as a fraction of max_thrust")

    def validate(self) -> None:
        for name in (
            "radius",
            "max_speed",
            "approach_gain",
            "heading_gain",
            "max_yaw_rate",
            "speed_gain",
            "yaw_rate_gain",
            "max_thrust",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"point control {name} must be finite and > 0, got {v}")
        for name in ("reverse_speed", "heading_deadzone", "standoff"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"point control {name} must be finite and >= 0, got {v}")
        if not 0.0 <= self.reverse_ratio <= 1.0:
            raise ValueError(f"reverse_ratio must be in [0, 1], got {self.reverse_ratio}")


def _damping(x: float, d1: float, d2: float, d3: float) -> float:
    return d1 * x + d2 * abs(x) * x + d3 * x * x * x


def allocate(
    tau_u: float, tau_r: float, hull: HullParams, max_thrust: float, reverse_ratio: float
) -> tuple[float, float]:
    """The nearest achievable wrench to (tau_u, tau_r), keeping yaw first.

    Each thruster gives T in [-reverse_ratio max_thrust, max_thrust]; with eq 4 (ENU
    signs) T_s - T_p = tau_r / (B/2) and T_p + T_s = tau_u. The difference is clamped to
    what the pair can make, then the common part to what is left.
    """
    lo, hi = -reverse_ratio * max_thrust, max_thrust
    half_b = 0.5 * hull.thruster_sep
    diff = tau_r / half_b
    dmax = hi - lo
    diff = max(-dmax, min(dmax, diff))
    half = 0.5 * abs(diff)
    common = 0.5 * tau_u
    common = max(lo + half, min(hi - half, common))
    return 2.0 * common, diff * half_b


@dataclass
class PointControlMemory:
    """The controller's small state: dead-zone latch and the heading held inside it."""

    aiming: bool = True
    held_heading: float | None = None

    def reset(self) -> None:
        self.aiming = True
        self.held_heading = None


@dataclass(frozen=True)
class PointControlOutput:
    tau_u: float
    tau_r: float
    distance: float
    u_d: float
    psi_d: float


def point_control(
    state,
    target: tuple[float, float],
    cfg: PointControlConfig,
    mem: PointControlMemory,
    hull: HullParams = MORVARID,
) -> PointControlOutput:
    """One step of the go-to-point / hold law (see the module docstring).

    ``state`` = [x, y, psi, u, v, r] (map ENU m, rad, body FLU m/s, rad/s);
    ``target`` = (e, n) in the same map frame. ``mem`` is updated in place.
    """
    x, y, psi, u, _v, r = (float(s) for s in state[:6])
    dx, dy = float(target[0]) - x, float(target[1]) - y
    d = math.hypot(dx, dy)
    dz = cfg.heading_deadzone
    if mem.aiming and d < 0.5 * dz:
        mem.aiming = False
        mem.held_heading = psi
    elif not mem.aiming and d > dz:
        mem.aiming = True
    if mem.aiming:
        psi_d = math.atan2(dy, dx)
    else:
        if mem.held_heading is None:
            mem.held_heading = psi
        psi_d = mem.held_heading
    e = float(wrap_pi(psi_d - psi))
    k = cfg.approach_gain
    if d > cfg.radius:
        c = math.cos(e)
        u_d = min(cfg.max_speed, k * d) * (c * c if c > 0.0 else 0.0)
    else:
        along = dx * math.cos(psi) + dy * math.sin(psi)
        u_d = max(-cfg.reverse_speed, min(cfg.max_speed, k * (along - cfg.standoff)))
    r_d = max(-cfg.max_yaw_rate, min(cfg.max_yaw_rate, cfg.heading_gain * e))
    p = hull
    tau_u = _damping(u_d, p.du, p.du2, p.du3) + p.m11 * cfg.speed_gain * (u_d - u)
    tau_r = _damping(r_d, p.dr, p.dr2, p.dr3) + p.m33 * cfg.yaw_rate_gain * (r_d - r)
    tau_u, tau_r = allocate(tau_u, tau_r, hull, cfg.max_thrust, cfg.reverse_ratio)
    return PointControlOutput(tau_u, tau_r, d, u_d, psi_d)


def wrench_to_thrust(tau_u: float, tau_r: float, hull: HullParams = MORVARID):
    """(T_port, T_stbd) for a wrench (``morvarid_model.dynamics.tau_to_thrust``)."""
    return tau_to_thrust(tau_u, tau_r, hull)
