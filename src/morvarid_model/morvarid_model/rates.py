"""Eq 2 + 5 (the hull's rates) and eq 4 (thrust to tau) in plain floats: their one home.

The simulator (``hull_sim``), the EKF's process model (``morvarid_ekf.model``) and the
numpy reference (``dynamics.f``, ``dynamics.jacobian``, ``dynamics.thrust_to_tau``) all
call these. Plain ``math`` floats, not numpy: for a 6-state model numpy's per-call
overhead on tiny arrays costs more than the arithmetic (``bench/bench_model.py``,
``bench/bench_ekf.py``). Model and sign conventions: ``dynamics`` (Fossen 2011 eq
10.1-10.3 for the current, Do et al. 2004 for C(nu)).

Design notes: ``docs/design/model.md``, section ``morvarid_model.rates``.
"""

from __future__ import annotations

import linecache
import math
import re
from typing import NamedTuple

import numpy as np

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
        p.dvr,
        p.drv,
    )


# Eq 2 + 5 is written once, in the snippets below; ``deriv`` (the simulator's RK4 stage,
# values only), ``rates`` (values and partials, the EKF with current states) and
# ``still_water_rates`` (the EKF's default) are generated from them, so the three fast
# paths share one text of the equations without calling each other (a call per RK4
# stage or EKF step costs more than the arithmetic). ``inspect.getsource`` shows each.
_UNPACK = """
    im11, im22, im33, m22, m11, m12, du, du2, du3, dv, dv2, dv3, dr, dr2, dr3, dvr, drv = k
    c = math.cos(psi)
    s = math.sin(psi)
"""
# the current in the body frame and the velocity relative to the water (Fossen 10.1-10.3)
_RELATIVE = """
    uc = c * ce + s * cn
    vc = c * cn - s * ce
    ur = u - uc
    vr = v - vc
"""
_STILL_WATER = """
    uc = vc = 0.0
    ur = u
    vr = v
"""
# eq 5: M nu_r' = tau - C(nu_r) nu_r - D(nu_r) nu_r (Do et al. 2004 C, D = d1 x + d2 |x| x
# + d3 x^3), plus nu_c' = [r v_c, -r u_c, 0] of a constant earth-fixed current; the
# ``coupled`` model adds Fossen's linear cross damping D23 = dvr (Y_r) and D32 = drv (N_v),
# both 0 in the paper's ``diagonal`` model (x - 0.0 is exact: its numbers do not change)
_EQ5 = """
    aur = ur if ur >= 0.0 else -ur
    avr = vr if vr >= 0.0 else -vr
    ar = r if r >= 0.0 else -r
    ud = (m22 * vr * r - ur * (du + aur * du2 + ur * ur * du3) + tu) * im11 + r * vc
    vd = (-m11 * ur * r - vr * (dv + avr * dv2 + vr * vr * dv3) - dvr * r + tv) * im22 - r * uc
    rd = (m12 * ur * vr - drv * vr - r * (dr + ar * dr2 + r * r * dr3) + tr) * im33
"""
# eq 2: eta' = R(psi) nu
_EQ2 = """
    xd = u * c - v * s
    yd = u * s + v * c
"""
# slopes of the damping, d(D_i(x) x)/dx / m_i
_SLOPES = """
    ddu = (du + 2.0 * du2 * aur + 3.0 * du3 * ur * ur) * im11
    ddv = (dv + 2.0 * dv2 * avr + 3.0 * dv3 * vr * vr) * im22
    ddr = (dr + 2.0 * dr2 * ar + 3.0 * dr3 * r * r) * im33
"""
# partials of nu' with respect to the body-frame current (uc, vc), then chained to psi
# (d(uc)/d(psi) = vc, d(vc)/d(psi) = -uc) and to (ce, cn) (d(uc, vc)/d(ce, cn) =
# [[c, s], [-s, c]])
_CURRENT_PARTIALS = """
    u_uc = ddu
    u_vc = r - m22 * r * im11
    v_uc = m11 * r * im22 - r
    v_vc = ddv
    r_uc = -m12 * vr * im33
    r_vc = (drv - m12 * ur) * im33
    Ju = (u_uc * vc - u_vc * uc, -ddu, m22 * r * im11, m22 * vr * im11 + vc,
          u_uc * c - u_vc * s, u_uc * s + u_vc * c)
    Jv = (v_uc * vc - v_vc * uc, -m11 * r * im22, -ddv, -(m11 * ur + dvr) * im22 - uc,
          v_uc * c - v_vc * s, v_uc * s + v_vc * c)
    Jr = (r_uc * vc - r_vc * uc, m12 * vr * im33, (m12 * ur - drv) * im33, -ddr,
          r_uc * c - r_vc * s, r_uc * s + r_vc * c)
"""


def _generate(name: str, args: str, doc: str, *parts: str, ret: str, lib=math):
    src = f"def {name}({args}):\n    {doc!r}\n" + "".join(parts) + f"    return {ret}\n"
    filename = f"<morvarid_model.rates.{name}>"
    linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
    ns: dict = {"math": lib}
    exec(compile(src, filename, "exec"), ns)
    fn = ns[name]
    fn.__module__ = __name__
    return fn


deriv = _generate(
    "deriv",
    "psi, u, v, r, tu, tv, tr, ce, cn, k",
    "Eq 2 + 5: (x', y', u', v', r') for body force (tu, tv, tr) and ENU current (ce, cn)"
    " (psi' = r); k = hull_coeffs(p).",
    _UNPACK, _RELATIVE, _EQ5, _EQ2,
    ret="xd, yd, ud, vd, rd",
)  # fmt: skip

rates = _generate(
    "rates",
    "psi, u, v, r, tu, tv, tr, ce, cn, k",
    "deriv's rates and their analytic partials: (xd, yd, ud, vd, rd, Ju, Jv, Jr), Ju the"
    " partials of u' by (psi, u, v, r, c_e, c_n), likewise Jv, Jr.",
    _UNPACK, _RELATIVE, _EQ5, _EQ2, _SLOPES, _CURRENT_PARTIALS,
    ret="xd, yd, ud, vd, rd, Ju, Jv, Jr",
)  # fmt: skip

still_water_rates = _generate(
    "still_water_rates",
    "psi, u, v, r, tu, tv, tr, k",
    "rates with no current, flat and without the partials that vanish (by psi, by the"
    " current): (c, s, xd, yd, ud, vd, rd, uu, uv, ur, vu, vv, vr, ru, rv, rr), uv ="
    " d(u')/dv and so on; the EKF's default, current-free filter.",
    _UNPACK, _STILL_WATER, _EQ5, _EQ2, _SLOPES,
    ret="(c, s, xd, yd, ud, vd, rd, -ddu, m22 * r * im11, m22 * vr * im11, -m11 * r * im22,"
    " -ddv, -(m11 * ur + dvr) * im22, m12 * vr * im33, (m12 * ur - drv) * im33, -ddr)",
)  # fmt: skip


# the same text for numpy arrays (many trajectories at once: ``morvarid_ident``'s
# output-error fit): the branch-free absolute values become ``abs``, math becomes numpy
deriv_array = _generate(
    "deriv_array",
    "psi, u, v, r, tu, tv, tr, ce, cn, k",
    "deriv on numpy arrays (broadcast; the entries of k may be arrays too).",
    _UNPACK, _RELATIVE, re.sub(r"(\w+) if \1 >= 0.0 else -\1", r"abs(\1)", _EQ5), _EQ2,
    ret="xd, yd, ud, vd, rd",
    lib=np,
)  # fmt: skip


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
    half_b, cos_m, sin_m, x_t = g
    total = t_port + t_stbd
    tv = total * sin_m
    return total * cos_m, tv, (t_stbd - t_port) * half_b * cos_m + x_t * tv
