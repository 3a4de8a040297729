"""Eq 2 + 5 (the hull's rates) and eq 4 (thrust to tau) in plain floats: their one home.

The simulator (``hull_sim``), the EKF's process model (``morvarid_ekf.model``) and the
numpy reference (``dynamics.f``, ``dynamics.jacobian``, ``dynamics.thrust_to_tau``) all
call these. Plain ``math`` floats, not numpy: for a 6-state model numpy's per-call
overhead on tiny arrays costs more than the arithmetic (``bench/bench_model.py``,
``bench/bench_ekf.py``). Model and sign conventions: ``dynamics`` (Fossen 2011 eq
10.1-10.3 for the current, Do et al. 2004 for C(nu)).

- ``deriv``: eq 2 + 5 rates (x', y', u', v', r'); psi' = r.
- ``rates``: the same rates and their analytic partial derivatives (the Jacobian).
- ``still_water_rates``: ``rates`` with no current, without the vanishing partials.
- ``thrust_lines`` / ``tau``: eq 4 with the thrust lines' misalignment.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .params import HullParams


def hull_coeffs(p: HullParams) -> tuple:
    """Constants ``k`` of ``deriv`` / ``rates`` for a hull."""
    return (
        1.0 / p.m11,
        1.0 / p.m22,
        1.0 / p.m33,
        p.m22,
        p.m11,
        p.m11 - p.m22,
        p.du,
        p.du2,
        p.du3,
        p.dv,
        p.dv2,
        p.dv3,
        p.dr,
        p.dr2,
        p.dr3,
    )


def deriv(psi, u, v, r, fu, fv, fr, cx, cy, k):
    """Eq 2 + 5: (x', y', u', v', r') for body force (fu, fv, fr), ENU current (cx, cy).

    The current enters through the relative velocity nu_r = nu - R(psi)^T [c, 0]; the
    damping D(nu_r) nu_r = d1 x + d2 |x| x + d3 x^3 per axis; ``k = hull_coeffs(p)``.
    """
    im11, im22, im33, m22, m11, m12, du, du2, du3, dv, dv2, dv3, dr, dr2, dr3 = k
    c = math.cos(psi)
    sn = math.sin(psi)
    uc = c * cx + sn * cy
    vc = c * cy - sn * cx
    ur = u - uc
    vr = v - vc
    a_ur = ur if ur >= 0.0 else -ur
    a_vr = vr if vr >= 0.0 else -vr
    a_r = r if r >= 0.0 else -r
    d_u = (m22 * vr * r - ur * (du + a_ur * du2 + ur * ur * du3) + fu) * im11 + r * vc
    d_v = (-m11 * ur * r - vr * (dv + a_vr * dv2 + vr * vr * dv3) + fv) * im22 - r * uc
    d_r = (m12 * ur * vr - r * (dr + a_r * dr2 + r * r * dr3) + fr) * im33
    return u * c - v * sn, u * sn + v * c, d_u, d_v, d_r


def _damping_slopes(ur, vr, r, k):
    """d(D_i(x) x)/dx / m_i of the three axes at (ur, vr, r)."""
    im11, im22, im33, _, _, _, du, du2, du3, dv, dv2, dv3, dr, dr2, dr3 = k
    aur = ur if ur >= 0.0 else -ur
    avr = vr if vr >= 0.0 else -vr
    ar = r if r >= 0.0 else -r
    return (
        (du + 2.0 * du2 * aur + 3.0 * du3 * ur * ur) * im11,
        (dv + 2.0 * dv2 * avr + 3.0 * dv3 * vr * vr) * im22,
        (dr + 2.0 * dr2 * ar + 3.0 * dr3 * r * r) * im33,
    )


def rates(psi, u, v, r, tu, tv, tr, ce, cn, k):
    """``deriv`` and its analytic partial derivatives (plain floats).

    Returns ``(xd, yd, ud, vd, rd, Ju, Jv, Jr)`` where ``Ju`` is the tuple of partials of
    u' with respect to (psi, u, v, r, c_e, c_n), likewise ``Jv`` and ``Jr``; the
    kinematic partials follow from xd, yd and cos/sin (``dynamics.jacobian``).
    """
    im11, im22, im33, m22, m11, m12 = k[:6]
    xd, yd, ud, vd, rd = deriv(psi, u, v, r, tu, tv, tr, ce, cn, k)
    c = math.cos(psi)
    s = math.sin(psi)
    uc = c * ce + s * cn  # current in the body frame
    vc = c * cn - s * ce
    ur = u - uc
    vr = v - vc
    ddu, ddv, ddr = _damping_slopes(ur, vr, r, k)
    # partials with respect to the body-frame current (uc, vc)
    u_uc = ddu
    u_vc = r - m22 * r * im11
    v_uc = m11 * r * im22 - r
    v_vc = ddv
    r_uc = -m12 * vr * im33
    r_vc = -m12 * ur * im33
    # d(uc)/d(psi) = vc, d(vc)/d(psi) = -uc; d(uc, vc)/d(ce, cn) = [[c, s], [-s, c]]
    Ju = (
        u_uc * vc - u_vc * uc,
        -ddu,
        m22 * r * im11,
        m22 * vr * im11 + vc,
        u_uc * c - u_vc * s,
        u_uc * s + u_vc * c,
    )
    Jv = (
        v_uc * vc - v_vc * uc,
        -m11 * r * im22,
        -ddv,
        -m11 * ur * im22 - uc,
        v_uc * c - v_vc * s,
        v_uc * s + v_vc * c,
    )
    Jr = (
        r_uc * vc - r_vc * uc,
        m12 * vr * im33,
        m12 * ur * im33,
        -ddr,
        r_uc * c - r_vc * s,
        r_uc * s + r_vc * c,
    )
    return xd, yd, ud, vd, rd, Ju, Jv, Jr


def still_water_rates(psi, u, v, r, tu, tv, tr, k):
    """``rates`` without a current (c_e = c_n = 0), flat, without the vanishing terms.

    Returns ``(c, s, xd, yd, ud, vd, rd, uu, uv, ur, vu, vv, vr, ru, rv, rr)`` with
    c, s = cos, sin(psi) and ``uv`` = d(u')/dv and so on. In still water nu' does not
    depend on psi, so those partials are zero and left out; the values are ``deriv``'s
    with no current (the EKF's default, current-free filter uses this form).
    """
    im11, im22, im33, m22, m11, m12 = k[:6]
    xd, yd, ud, vd, rd = deriv(psi, u, v, r, tu, tv, tr, 0.0, 0.0, k)
    ddu, ddv, ddr = _damping_slopes(u, v, r, k)
    return (
        math.cos(psi),
        math.sin(psi),
        xd,
        yd,
        ud,
        vd,
        rd,
        -ddu,
        m22 * r * im11,
        m22 * v * im11,
        -m11 * r * im22,
        -ddv,
        -m11 * u * im22,
        m12 * v * im33,
        m12 * u * im33,
        -ddr,
    )


class ThrustLines(NamedTuple):
    """Eq 4's geometry: half the thruster separation B/2, the misalignment's cos/sin,
    and the thrusters' x position (aft negative)."""

    half_b: float
    cos_m: float
    sin_m: float
    x_t: float


def thrust_lines(p: HullParams, misalignment: float = 0.0) -> ThrustLines:
    """The eq 4 geometry of a hull, thrust lines yawed by ``misalignment`` (rad, + CCW)."""
    return ThrustLines(0.5 * p.thruster_sep, math.cos(misalignment), math.sin(misalignment),
                       p.thruster_x)  # fmt: skip


def tau(t_port: float, t_stbd: float, g: ThrustLines) -> tuple[float, float, float]:
    """Eq 4 with ENU signs: (tau_u, tau_v, tau_r) = (T cos m, T sin m, (T_s - T_p) B/2 cos m
    + x_t T sin m), T = T_p + T_s.

    More starboard thrust turns the boat to port (CCW, positive r). A misalignment m
    yaws both thrust lines: the forward part shrinks by cos m, a side force T sin m
    appears and makes a yaw moment x_t T sin m about the centre.
    """
    total = t_port + t_stbd
    tv = total * g.sin_m
    return total * g.cos_m, tv, (t_stbd - t_port) * g.half_b * g.cos_m + g.x_t * tv
