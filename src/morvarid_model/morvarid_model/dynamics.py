"""3-DOF hull dynamics (paper eq 2, 4, 5; Fossen 2011 ch. 6 and 10 for the current).

State ``s = [x, y, psi, u, v, r]``: position in the ``map`` ENU plane (m), yaw psi
(rad, 0 = East, counter-clockwise positive: REP-103, the paper's "from East"), and the
body-frame velocity over ground nu = [u, v, r] (FLU: u forward, v to port, r CCW).

Design notes: ``docs/design/model.md``, section ``morvarid_model.dynamics``.
"""

from __future__ import annotations

import numpy as np

from . import rates as _rates
from .params import HullParams

X, Y, PSI, U, V, R = range(6)


def thrust_to_tau(
    t_port: float, t_stbd: float, p: HullParams, misalignment: float = 0.0
) -> np.ndarray:
    """Eq 4 with ENU signs: tau = [T_p + T_s, 0, (T_s - T_p) B/2] (``rates.tau``).

    More starboard thrust turns the boat to port (CCW, positive r), as the paper says of
    its first left turn. ``misalignment`` (rad, + CCW) yaws both thrust lines: the
    forward part shrinks by cos, a side force (T_p + T_s) sin appears (tau_v) and it
    makes a yaw moment x_t * F_y about the centre (x_t = thruster_x, aft negative).
    """
    return np.array(_rates.tau(t_port, t_stbd, _rates.thrust_lines(p, misalignment)))


def tau_to_thrust(tau_u: float, tau_r: float, p: HullParams) -> tuple[float, float]:
    """Inverse of eq 4 (no misalignment): (T_port, T_stbd) for a surge force and yaw moment."""
    diff = tau_r / (0.5 * p.thruster_sep)  # T_s - T_p
    return 0.5 * (tau_u - diff), 0.5 * (tau_u + diff)


def f(
    s: np.ndarray, tau: np.ndarray, p: HullParams, current=(0.0, 0.0), tau_w=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """Continuous-time state derivative s' = f(s, tau; current, tau_w) (``rates.deriv``).

    ``tau`` = [tau_u, tau_v, tau_r] (N, N, N m); ``tau_w`` the environmental
    disturbance (waves, wind) in the body frame; ``current`` the ENU water velocity.
    """
    _, _, psi, u, v, r = (float(x) for x in s)
    fu, fv, fr = (float(tau[i]) + float(tau_w[i]) for i in range(3))
    xd, yd, ud, vd, rd = _rates.deriv(
        psi, u, v, r, fu, fv, fr, float(current[0]), float(current[1]), _rates.hull_coeffs(p)
    )
    return np.array([xd, yd, r, ud, vd, rd])


def jacobian(s: np.ndarray, tau: np.ndarray, p: HullParams, current=(0.0, 0.0)) -> np.ndarray:
    """Analytic Jacobian df/ds (6x6) of ``f`` (``rates.rates``; tau, tau_w do not depend on s)."""
    _, _, psi, u, v, r = (float(x) for x in s)
    xd, yd, _, _, _, Ju, Jv, Jr = _rates.rates(
        psi, u, v, r, float(tau[0]), float(tau[1]), float(tau[2]),
        float(current[0]), float(current[1]), _rates.hull_coeffs(p),
    )  # fmt: skip
    c, sn = np.cos(psi), np.sin(psi)
    J = np.zeros((6, 6))
    J[X, PSI], J[X, U], J[X, V] = -yd, c, -sn
    J[Y, PSI], J[Y, U], J[Y, V] = xd, sn, c
    J[PSI, R] = 1.0
    for row, partials in ((U, Ju), (V, Jv), (R, Jr)):
        J[row, PSI], J[row, U], J[row, V], J[row, R] = partials[:4]
    return J


def rk4_step(
    s: np.ndarray,
    tau: np.ndarray,
    dt: float,
    p: HullParams,
    current=(0.0, 0.0),
    tau_w=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """One classical Runge-Kutta 4 step of ``f`` with tau, current and tau_w held."""
    k1 = f(s, tau, p, current, tau_w)
    k2 = f(s + 0.5 * dt * k1, tau, p, current, tau_w)
    k3 = f(s + 0.5 * dt * k2, tau, p, current, tau_w)
    k4 = f(s + dt * k3, tau, p, current, tau_w)
    return s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def sway_yaw_matrix(p: HullParams, u0: float) -> np.ndarray:
    """Linearised sway-yaw dynamics d[v, r]/dt = A [v, r] about straight motion at u0.

    From eq 5 with v = r = 0 (no current): A = [[-dv/m22, -(m11 u0 + dvr)/m22],
    [((m11 - m22) u0 - drv)/m33, -dr/m33]] (dvr = drv = 0 in the diagonal model). The
    Munk moment (m11 - m22) u v is destabilising when m22 > m11 and the model has no Y_r /
    N_v cross damping, so straight running is directionally unstable above
    ``critical_speed(p)``: det A < 0 gives a positive real eigenvalue.
    """
    return np.array(
        [
            [-p.dv / p.m22, -(p.m11 * u0 + p.dvr) / p.m22],
            [((p.m11 - p.m22) * u0 - p.drv) / p.m33, -p.dr / p.m33],
        ]
    )


def critical_speed(p: HullParams) -> float:
    """Surge speed above which straight running is directionally unstable (inf if never).

    det(sway_yaw_matrix) m22 m33 = dv dr + (m11 u0 + dvr)((m11 - m22) u0 - drv), a
    quadratic in u0; its smallest positive root. Diagonal model: u0 = sqrt(dv dr / (m11
    (m22 - m11))), for Morvarid's Table 2 masses and design damping about 0.56 m/s,
    below the 1.1-1.5 m/s survey speed: the paper's model needs closed-loop heading
    control to hold a line (a symmetric-thrust open-loop run that is perturbed at all
    settles into a steady turn of about 10 deg/s). ``MORVARID_COUPLED``: 1.84 m/s.
    """
    if p.dvr == 0.0 and p.drv == 0.0:
        if p.m22 <= p.m11:
            return float("inf")
        return float(np.sqrt(p.dv * p.dr / (p.m11 * (p.m22 - p.m11))))
    a = p.m11 * (p.m11 - p.m22)
    b = p.dvr * (p.m11 - p.m22) - p.m11 * p.drv
    c = p.dv * p.dr - p.dvr * p.drv
    roots = [z.real for z in np.roots([a, b, c]) if abs(z.imag) < 1e-12 and z.real > 0]
    return float(min(roots)) if roots else float("inf")
