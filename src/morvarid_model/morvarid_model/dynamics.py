"""3-DOF hull dynamics (paper eq 2, 4, 5; Fossen 2011 ch. 6 and 10 for the current).

State ``s = [x, y, psi, u, v, r]``: position in the ``map`` ENU plane (m), yaw psi
(rad, 0 = East, counter-clockwise positive: REP-103, the paper's "from East"), and the
body-frame velocity over ground nu = [u, v, r] (FLU: u forward, v to port, r CCW).

The water current ``vc = (Vc_east, Vc_north)`` is constant or slowly varying in the
map frame and enters through the relative velocity nu_r = nu - R(psi)^T [vc, 0]
(Fossen 2011 eq 10.1-10.3): hydrodynamic damping and Coriolis act on nu_r, so

    eta' = R(psi) nu                                   (eq 2)
    nu_r' = M^-1 (tau + tau_w - C(nu_r) nu_r - D(nu_r) nu_r)   (eq 5)
    nu'  = nu_r' + nu_c',   nu_c' = [r v_c, -r u_c, 0] for a constant earth-fixed current

with M = diag(m11, m22, m33), the C terms of Do et al. 2004 (the paper prints
+(m11/m22) u r in v'; the sign here is Do's and Fossen's: -(m11/m22) u r), and
D(nu) nu = d1 x + d2 |x| x + d3 x^3 per axis.
"""

from __future__ import annotations

import numpy as np

from .params import HullParams

X, Y, PSI, U, V, R = range(6)


def thrust_to_tau(
    t_port: float, t_stbd: float, p: HullParams, misalignment: float = 0.0
) -> np.ndarray:
    """Eq 4 with ENU signs: tau = [T_p + T_s, 0, (T_s - T_p) B/2].

    More starboard thrust turns the boat to port (CCW, positive r), as the paper says of
    its first left turn. ``misalignment`` (rad, + CCW) yaws both thrust lines: the
    forward part shrinks by cos, a side force (T_p + T_s) sin appears (tau_v) and it
    makes a yaw moment x_t * F_y about the centre (x_t = thruster_x, aft negative).
    """
    c, s = np.cos(misalignment), np.sin(misalignment)
    total = t_port + t_stbd
    tau_u = total * c
    tau_v = total * s
    tau_r = (t_stbd - t_port) * 0.5 * p.thruster_sep * c + p.thruster_x * tau_v
    return np.array([tau_u, tau_v, tau_r])


def tau_to_thrust(tau_u: float, tau_r: float, p: HullParams) -> tuple[float, float]:
    """Inverse of eq 4 (no misalignment): (T_port, T_stbd) for a surge force and yaw moment."""
    diff = tau_r / (0.5 * p.thruster_sep)  # T_s - T_p
    return 0.5 * (tau_u - diff), 0.5 * (tau_u + diff)


def _damping(x: float, d1: float, d2: float, d3: float) -> float:
    return d1 * x + d2 * abs(x) * x + d3 * x * x * x


def _ddamping(x: float, d1: float, d2: float, d3: float) -> float:
    return d1 + 2.0 * d2 * abs(x) + 3.0 * d3 * x * x


def f(
    s: np.ndarray, tau: np.ndarray, p: HullParams, current=(0.0, 0.0), tau_w=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """Continuous-time state derivative s' = f(s, tau; current, tau_w).

    ``tau`` = [tau_u, tau_v, tau_r] (N, N, N m); ``tau_w`` the environmental
    disturbance (waves, wind) in the body frame; ``current`` the ENU water velocity.
    """
    _, _, psi, u, v, r = s
    c, sn = np.cos(psi), np.sin(psi)
    vcx, vcy = current
    uc = c * vcx + sn * vcy
    vc = -sn * vcx + c * vcy
    ur, vr = u - uc, v - vc
    m11, m22, m33 = p.m11, p.m22, p.m33
    du_r = (m22 * vr * r - _damping(ur, p.du, p.du2, p.du3) + tau[0] + tau_w[0]) / m11
    dv_r = (-m11 * ur * r - _damping(vr, p.dv, p.dv2, p.dv3) + tau[1] + tau_w[1]) / m22
    dr = ((m11 - m22) * ur * vr - _damping(r, p.dr, p.dr2, p.dr3) + tau[2] + tau_w[2]) / m33
    return np.array(
        [
            u * c - v * sn,
            u * sn + v * c,
            r,
            du_r + r * vc,
            dv_r - r * uc,
            dr,
        ]
    )


def jacobian(s: np.ndarray, tau: np.ndarray, p: HullParams, current=(0.0, 0.0)) -> np.ndarray:
    """Analytic Jacobian df/ds (6x6) of ``f`` (tau and tau_w do not depend on s)."""
    _, _, psi, u, v, r = s
    c, sn = np.cos(psi), np.sin(psi)
    vcx, vcy = current
    uc = c * vcx + sn * vcy
    vc = -sn * vcx + c * vcy
    duc = vc  # d uc / d psi = -sn vcx + c vcy
    dvc = -uc  # d vc / d psi
    ur, vr = u - uc, v - vc
    m11, m22, m33 = p.m11, p.m22, p.m33
    ddu = _ddamping(ur, p.du, p.du2, p.du3)
    ddv = _ddamping(vr, p.dv, p.dv2, p.dv3)
    ddr = _ddamping(r, p.dr, p.dr2, p.dr3)
    J = np.zeros((6, 6))
    J[X, PSI] = -u * sn - v * c
    J[X, U] = c
    J[X, V] = -sn
    J[Y, PSI] = u * c - v * sn
    J[Y, U] = sn
    J[Y, V] = c
    J[PSI, R] = 1.0
    # u' = (m22 vr r - Du(ur) + ...)/m11 + r vc
    J[U, U] = -ddu / m11
    J[U, V] = m22 * r / m11
    J[U, R] = m22 * vr / m11 + vc
    J[U, PSI] = (m22 * r * (-dvc) + ddu * duc) / m11 + r * dvc
    # v' = (-m11 ur r - Dv(vr) + ...)/m22 - r uc
    J[V, U] = -m11 * r / m22
    J[V, V] = -ddv / m22
    J[V, R] = -m11 * ur / m22 - uc
    J[V, PSI] = (-m11 * r * (-duc) + ddv * dvc) / m22 - r * duc
    # r' = ((m11 - m22) ur vr - Dr(r) + ...)/m33
    J[R, U] = (m11 - m22) * vr / m33
    J[R, V] = (m11 - m22) * ur / m33
    J[R, R] = -ddr / m33
    J[R, PSI] = (m11 - m22) * (-duc * vr - ur * dvc) / m33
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


def wrap_angle(a):
    """Wrap an angle (or array) to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def sway_yaw_matrix(p: HullParams, u0: float) -> np.ndarray:
    """Linearised sway-yaw dynamics d[v, r]/dt = A [v, r] about straight motion at u0.

    From eq 5 with v = r = 0 (no current): A = [[-dv/m22, -m11 u0/m22],
    [(m11 - m22) u0/m33, -dr/m33]]. The Munk moment (m11 - m22) u v is destabilising
    when m22 > m11 and the model has no Y_r / N_v cross damping, so straight running is
    directionally unstable above ``critical_speed(p)``: det A < 0 gives a positive real
    eigenvalue.
    """
    return np.array(
        [
            [-p.dv / p.m22, -p.m11 * u0 / p.m22],
            [(p.m11 - p.m22) * u0 / p.m33, -p.dr / p.m33],
        ]
    )


def critical_speed(p: HullParams) -> float:
    """Surge speed above which straight running is directionally unstable (inf if never).

    det(sway_yaw_matrix) = (dv dr + m11 (m11 - m22) u0^2) / (m22 m33) changes sign at
    u0 = sqrt(dv dr / (m11 (m22 - m11))). For Morvarid's Table 2 masses and design
    damping this is about 0.56 m/s, below the 1.1-1.5 m/s survey speed: the paper's model
    needs closed-loop heading control to hold a line (a symmetric-thrust open-loop run
    that is perturbed at all settles into a steady turn of about 10 deg/s).
    """
    if p.m22 <= p.m11:
        return float("inf")
    return float(np.sqrt(p.dv * p.dr / (p.m11 * (p.m22 - p.m11))))
