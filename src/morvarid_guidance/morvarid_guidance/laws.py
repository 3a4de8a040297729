"""Guidance and control laws as pure functions and small state classes (no rclpy).

The paper's search ball and potential field (eq 10-13), its thrust law (eq 14) and
preset thrust (eq 15); LOS, ILOS and ALOS after Fossen (2011, ch. 10 and 12).
Map frame ENU, yaw 0 = East, CCW positive; cross-track error + to port.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.laws``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_model.params import HullParams
from morvarid_model.rates import tau, thrust_lines


def _damp(x: float, d1: float, d2: float, d3: float) -> float:
    return d1 * x + d2 * abs(x) * x + d3 * x * x * x


# ---------------------------------------------------------------------- LOS family
def los_heading(e: float, path_angle: float, lookahead: float) -> float:
    """Lookahead-based LOS: psi_d = pi_p - atan(e / Delta) (e + to port)."""
    return wrap_pi(path_angle - math.atan2(e, lookahead))


@dataclass
class ILOS:
    """Integral LOS (Borhaug et al. 2008): integral state ``e_int`` (m)."""

    lookahead: float = 8.0
    sigma: float = 0.4
    int_max: float = 30.0  # m, bound of e_int (anti-windup)
    e_int: float = 0.0

    def heading(self, e: float, path_angle: float, dt: float, adapt: bool = True) -> float:
        d = self.lookahead
        if adapt and dt > 0:
            ee = e + self.sigma * self.e_int
            self.e_int += dt * d * e / (ee * ee + d * d)
            self.e_int = min(max(self.e_int, -self.int_max), self.int_max)
        return wrap_pi(path_angle - math.atan((e + self.sigma * self.e_int) / d))

    @property
    def crab(self) -> float:
        """The heading offset the integral holds on the path (rad, as ALOS's beta_hat)."""
        return math.atan(self.sigma * self.e_int / self.lookahead)

    def set_crab(self, beta: float) -> None:
        if self.sigma > 0:
            e_int = self.lookahead * math.tan(beta) / self.sigma
            self.e_int = min(max(e_int, -self.int_max), self.int_max)


@dataclass
class ALOS:
    """Adaptive LOS (Fossen 2023): crab-angle estimate ``beta_hat`` (rad)."""

    lookahead: float = 8.0
    gamma: float = 0.006  # rad / (m s)
    beta_max: float = math.radians(30.0)
    beta_hat: float = 0.0

    def heading(self, e: float, path_angle: float, dt: float, adapt: bool = True) -> float:
        d = self.lookahead
        if adapt and dt > 0:
            self.beta_hat += dt * self.gamma * d / math.sqrt(d * d + e * e) * e
            self.beta_hat = min(max(self.beta_hat, -self.beta_max), self.beta_max)
        return wrap_pi(path_angle - self.beta_hat - math.atan2(e, d))

    @property
    def crab(self) -> float:
        return self.beta_hat

    def set_crab(self, beta: float) -> None:
        self.beta_hat = min(max(beta, -self.beta_max), self.beta_max)


# ---------------------------------------------------------------------- search ball
def search_ball_points(
    points: np.ndarray,
    p,
    start: int,
    radius: float,
    max_points: int = 4,
    window: int = 64,
) -> np.ndarray:
    """Indices of the path points the search ball uses (the paper's "up to 4 points").

    The candidates are the points ahead of the boat on the path (index >= ``start``,
    the first point past the boat's projection, so the ball never pulls the boat back
    along the path) within ``radius`` (B_r = 2 L) of the boat position ``p``: the first
    contiguous run of them along the path. Of those the ``max_points`` farthest along
    are used. Which four the paper takes is not printed; the farthest ones give the
    longest look-ahead inside the ball (with the nearest ones the law limit-cycles on
    this hull model). Empty when no point ahead is inside the ball.
    """
    n = len(points)
    lo = max(0, int(start))
    hi = min(n, lo + int(window))
    if lo >= hi:
        return np.zeros(0, dtype=int)
    d = np.hypot(points[lo:hi, 0] - p[0], points[lo:hi, 1] - p[1])
    inside = np.flatnonzero(d <= radius)
    if inside.size == 0:
        return np.zeros(0, dtype=int)
    first = inside[0]
    run_end = first
    while run_end + 1 < d.size and d[run_end + 1] <= radius:
        run_end += 1
    idx = np.arange(first, run_end + 1) + lo
    return idx[-max_points:]


def potential_direction(p, pts: np.ndarray, k2: float = 1.0) -> float:
    """Eq 10-13: the desired direction delta (rad ENU) from the boat P to the points.

    d_i = sqrt((E_i - E_j)^2 + (N_i - N_j)^2) (eq 10), alpha_i = atan((N_i - N_j) /
    (E_i - E_j)) (eq 11, taken with atan2 for the quadrant), pot_i = k2 d_i (eq 12, the
    linear attractive field of gradient k2), delta = atan(sum pot_i sin alpha_i / sum
    pot_i cos alpha_i) (eq 13, atan2). Since pot_i sin alpha_i = k2 (N_i - N_j), delta
    is the direction from the boat to the centroid of the points; k2 cancels.
    """
    dx = pts[:, 0] - p[0]
    dy = pts[:, 1] - p[1]
    d = np.hypot(dx, dy)  # eq 10
    alpha = np.arctan2(dy, dx)  # eq 11
    pot = k2 * d  # eq 12
    return float(math.atan2(float(np.sum(pot * np.sin(alpha))), float(np.sum(pot * np.cos(alpha)))))


@dataclass(frozen=True)
class SearchBallGains:
    """Eq 14 coefficients and the unit choice (the paper prints no units).

    The bracket of eq 14 is b = z1 + |delta| + 3 (psi - path_angle) with z1 = k_z |e|
    (m), |delta| in degrees and the heading error in degrees (coefficient ``k_psi`` = 3,
    as printed); ``force_unit`` (N) turns one unit of b into thrust per side, keeping
    the paper's 1 : 1 : 3 ratios. ``k_r`` (units per deg/s of yaw rate) is not in the
    paper; 0 gives eq 14 as printed.

    Why the defaults of ``guidance.GuidanceConfig`` are force_unit = 5 N and k_r = 2:
    with Table 2's masses (m22 = 1453 > m11 = 735 kg) and the design-ratio damping, the
    hull of eq 5 (Do et al.'s sign, -(m11/m22) u r in v') is directionally unstable at
    1.1 m/s: the Munk moment (m11 - m22) u v outweighs the yaw damping (det of the
    linear sway-yaw matrix < 0). With the paper's misprinted +(m11/m22) u r it would be
    stable, which is perhaps why a law with no rate term worked in its simulation. Here
    the literal law in newtons (1 N per unit) limit-cycles with about 2.5 m SD on the
    field mission's lines (thrusters saturated 80 % of the time); 5 N per unit stiffens the heading term enough to stabilise the hull
    but leaves it lightly damped (zeta about 0.26 from the hull's own yaw damping), and
    with the 0.3 s thruster lag and a 10 Hz loop it still chatters between the thrust
    limits (0.65-0.92 m SD); the yaw-rate term k_r = 2 (10 N per deg/s per side)
    damps that (calm-water SD 0.001-0.014 m). ``test_guidance_closed_loop`` keeps the
    k_r = 0 case as evidence.
    """

    k_z: float = 1.0  # units per metre of |e|
    k_delta: float = 1.0  # units per degree of |delta - path_angle|
    k_psi: float = 3.0  # units per degree of heading error (the printed 3)
    force_unit: float = 5.0  # N per unit, per side
    k_r: float = 0.0  # units per deg/s of yaw rate (not in the paper; 0 = eq 14 as printed)


def search_ball_thrusts(
    e: float,
    delta: float,
    psi: float,
    path_angle: float,
    prim_force: float,
    g: SearchBallGains,
    r: float = 0.0,
    r_ref: float = 0.0,
) -> tuple[float, float]:
    """Eq 14: (T_port, T_stbd) from the side of the path, z1, delta and the heading.

    As printed:  right of the path: T_stbd = prim + z1 + |delta| + 3 (psi - path_angle),
    T_port = prim - (...); left: the signs swapped. Readings chosen here:
    - "right" is e < 0 (e + to port); right of the path needs a turn to port, i.e. more
      starboard thrust (eq 4 with ENU signs).
    - |delta| is the angle between the desired direction (eq 13) and the path,
      |wrap_pi(delta - path_angle)|: delta itself is an absolute direction, so |delta|
      would be 180 deg on every East->West line.
    - the heading term restores the heading on both sides: with psi counter-clockwise,
      the term is -3 (psi - path_angle) in the port-turn difference. The printed right
      case matches this with a clockwise (compass) psi; the printed left case has the
      opposite sign, which would push the heading away from the path on that side (a
      sign slip: only the offset terms z1 + |delta| change sign with the side).
    - z1 = k_z |e| ("z1 grows with the distance from the path").
    """
    side = 1.0 if e < 0.0 else -1.0
    z1 = g.k_z * abs(e)
    ddeg = math.degrees(abs(wrap_pi(delta - path_angle)))
    psi_err = math.degrees(wrap_pi(psi - path_angle))
    rate_err = math.degrees(r - r_ref)
    half_diff = g.force_unit * (
        side * (z1 + g.k_delta * ddeg) - g.k_psi * psi_err - g.k_r * rate_err
    )
    return prim_force - half_diff, prim_force + half_diff


def thrusts_to_wrench(t_port: float, t_stbd: float, hull: HullParams) -> tuple[float, float]:
    """Eq 4 (ENU, ``morvarid_model.rates.tau``): tau_u = T_p + T_s, tau_r = (T_s - T_p) B/2."""
    tau_u, _, tau_r = tau(t_port, t_stbd, thrust_lines(hull))
    return tau_u, tau_r


# ---------------------------------------------------------------------- controllers
@dataclass(frozen=True)
class HeadingGains:
    kp: float = 600.0  # N m / rad
    ki: float = 30.0  # N m / (rad s)
    kd: float = 900.0  # N m s / rad, on the measured yaw rate error r - r_d
    i_max: float = 40.0  # N m, bound of the integral term
    tau_max: float = 135.0  # N m
    model_ff: bool = True  # feed-forward D_r(r_d) - (m11 - m22) u v (Munk moment)


class HeadingController:
    """tau_r = kp e_psi + ki int e_psi - kd (r - r_d) + ff, e_psi = wrap_pi(psi_d - psi).

    The hull of Table 2 (m22 > m11) has a destabilising Munk moment (m11 - m22) u v in
    eq 5; the model feed-forward cancels it with the estimated u, v, so the PID sees
    m33 r' = -D_r(r) + tau (a stable first-order yaw) and tunes like one. ``u``, ``v`` are
    the velocities through the water (the Munk moment's), not over ground: in a current
    the guidance passes the odometry's minus the current (``Guidance.set_water_current``).
    """

    def __init__(self, gains: HeadingGains, hull: HullParams):
        self.g = gains
        self.hull = hull
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def update(
        self,
        psi_d: float,
        psi: float,
        r: float,
        dt: float,
        r_d: float = 0.0,
        u: float = 0.0,
        v: float = 0.0,
    ) -> float:
        g, h = self.g, self.hull
        err = wrap_pi(psi_d - psi)
        ff = 0.0
        if g.model_ff:
            ff = _damp(r_d, h.dr, h.dr2, h.dr3) - (h.m11 - h.m22) * u * v
        integral = self.integral + g.ki * err * dt
        integral = min(max(integral, -g.i_max), g.i_max)
        tau = g.kp * err + integral - g.kd * (r - r_d) + ff
        if abs(tau) > g.tau_max and (tau > 0) == (err > 0):
            integral = self.integral  # anti-windup: no integration into saturation
            tau = g.kp * err + integral - g.kd * (r - r_d) + ff
        self.integral = integral
        return min(max(tau, -g.tau_max), g.tau_max)


@dataclass(frozen=True)
class SpeedGains:
    kp: float = 400.0  # N / (m/s)
    ki: float = 40.0  # N / m
    i_max: float = 60.0  # N
    tau_max: float = 300.0  # N
    tau_min: float = -150.0  # N (reverse)
    model_ff: bool = True


class SpeedController:
    """tau_u = D_u(u_d - u_c) - m22 v_r r + kp (u_d - u) + ki int (u_d - u) (eq 5 steady
    state; u_c, v_r: the current along the body x axis and the sway through the water)."""

    def __init__(self, gains: SpeedGains, hull: HullParams):
        self.g = gains
        self.hull = hull
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def feedforward(self, u_d: float, v: float = 0.0, r: float = 0.0) -> float:
        h = self.hull
        return _damp(u_d, h.du, h.du2, h.du3) - h.m22 * v * r

    def update(
        self,
        u_d: float,
        u: float,
        dt: float,
        v: float = 0.0,
        r: float = 0.0,
        uc: float = 0.0,
        vc: float = 0.0,
    ) -> float:
        """``u_d``, ``u``, ``v`` over ground; ``uc``, ``vc`` the water current in the body
        frame (the damping acts on the speed through the water, u_d - uc at steady state)."""
        g = self.g
        err = u_d - u
        ff = self.feedforward(u_d - uc, v - vc, r) if g.model_ff else 0.0
        integral = min(max(self.integral + g.ki * err * dt, -g.i_max), g.i_max)
        tau = ff + g.kp * err + integral
        if (tau > g.tau_max and err > 0) or (tau < g.tau_min and err < 0):
            integral = self.integral
            tau = ff + g.kp * err + integral
        self.integral = integral
        return min(max(tau, g.tau_min), g.tau_max)
