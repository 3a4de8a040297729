"""morvarid_model.rates: eq 2 + 5 against the matrix form, its Jacobian, eq 4."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_model.params import HULLS, MORVARID

from morvarid_model import rates


def _matrix_form(s, tau, p, current):
    """eta' = R(psi) nu; M nu_r' = tau - C(nu_r) nu_r - D(nu_r) nu_r; nu' = nu_r' + nu_c'.

    Fossen's matrices written out (Do et al. 2004 C), independent of ``rates.deriv``.
    """
    _, _, psi, u, v, r = s
    Rm = np.array(
        [[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]]
    )
    nu = np.array([u, v, r])
    nu_c = Rm.T @ np.array([current[0], current[1], 0.0])
    ur, vr, _ = nu - nu_c
    M = np.diag([p.m11, p.m22, p.m33])
    C = np.array([[0, 0, -p.m22 * vr], [0, 0, p.m11 * ur], [p.m22 * vr, -p.m11 * ur, 0]])
    nr = np.array([ur, vr, r])
    d1 = np.array([p.du, p.dv, p.dr])
    d2 = np.array([p.du2, p.dv2, p.dr2])
    d3 = np.array([p.du3, p.dv3, p.dr3])
    Dn = d1 * nr + d2 * np.abs(nr) * nr + d3 * nr**3
    # the coupled model's linear cross damping (Fossen's D23 = Y_r, D32 = N_v; 0 if diagonal)
    Dn = Dn + np.array([[0, 0, 0], [0, 0, p.dvr], [0, p.drv, 0]]) @ nr
    nu_r_dot = np.linalg.solve(M, np.asarray(tau) - C @ nr - Dn)
    # a constant earth-fixed current seen from the rotating body: nu_c' = [r v_c, -r u_c, 0]
    nu_c_dot = np.array([r * nu_c[1], -r * nu_c[0], 0.0])
    return np.concatenate([Rm @ nu, nu_r_dot + nu_c_dot])


STATES = [
    (3.0, -2.0, 0.4, 1.2, 0.1, 0.05),
    (0.0, 0.0, -2.9, -0.3, -0.2, -0.12),
    (10.0, 5.0, math.pi / 2, 0.0, 0.0, 0.0),
]


@pytest.mark.parametrize("hull", sorted(HULLS))
@pytest.mark.parametrize("s", STATES)
def test_deriv_is_eq2_and_eq5_in_matrix_form(hull, s):
    p = HULLS[hull]
    k = rates.hull_coeffs(p)
    tau = (80.0 * p.m11 / 735.0, 3.0 * p.m22 / 1453.0, -12.0 * p.m33 / 1150.0)
    for current in ((0.0, 0.0), (0.3, -0.4)):
        xd, yd, ud, vd, rd = rates.deriv(*s[2:], *tau, *current, k)
        want = _matrix_form(s, tau, p, current)
        got = np.array([xd, yd, s[5], ud, vd, rd])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("hull", ["morvarid", "morvarid_coupled"])
@pytest.mark.parametrize("s", STATES)
def test_rates_partials_against_central_differences(hull, s):
    k = rates.hull_coeffs(HULLS[hull])
    tau = (90.0, 2.0, -15.0)
    cur = (0.25, -0.35)
    x = [s[2], s[3], s[4], s[5], cur[0], cur[1]]  # psi, u, v, r, c_e, c_n

    def nu_dot(z):
        return np.array(rates.deriv(z[0], z[1], z[2], z[3], *tau, z[4], z[5], k)[2:])

    _, _, _, _, _, Ju, Jv, Jr = rates.rates(*x[:4], *tau, *cur, k)
    J = np.array([Ju, Jv, Jr])
    for i in range(6):
        h = 1e-6
        e = np.zeros(6)
        e[i] = h
        num = (nu_dot(np.array(x) + e) - nu_dot(np.array(x) - e)) / (2 * h)
        np.testing.assert_allclose(J[:, i], num, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("hull", ["morvarid", "morvarid_coupled"])
@pytest.mark.parametrize("s", STATES)
def test_still_water_rates_are_rates_with_no_current(hull, s):
    k = rates.hull_coeffs(HULLS[hull])
    tau = (60.0, 0.0, 9.0)
    psi, u, v, r = s[2:]
    c, sn, xd, yd, ud, vd, rd, uu, uv, ur, vu, vv, vr, ru, rv, rr = rates.still_water_rates(
        psi, u, v, r, *tau, k
    )
    full = rates.rates(psi, u, v, r, *tau, 0.0, 0.0, k)
    assert (xd, yd, ud, vd, rd) == full[:5]
    assert (c, sn) == (math.cos(psi), math.sin(psi))
    assert (uu, uv, ur) == full[5][1:4]
    assert (vu, vv, vr) == full[6][1:4]
    assert (ru, rv, rr) == full[7][1:4]


def test_tau_is_eq4_with_enu_signs_and_misalignment():
    p = MORVARID
    tu, tv, tr = rates.tau(40.0, 80.0, rates.thrust_lines(p))
    assert (tu, tv) == (120.0, 0.0)
    assert tr == pytest.approx(40.0 * p.thruster_sep / 2)  # more starboard thrust: CCW
    m = math.radians(3.0)
    tu, tv, tr = rates.tau(60.0, 60.0, rates.thrust_lines(p, m))
    assert tu == pytest.approx(120.0 * math.cos(m))
    assert tv == pytest.approx(120.0 * math.sin(m))
    assert tr == pytest.approx(p.thruster_x * 120.0 * math.sin(m))


@pytest.mark.parametrize("hull", ["morvarid", "morvarid_coupled"])
def test_deriv_array_is_deriv_elementwise(hull):
    k = rates.hull_coeffs(HULLS[hull])
    rng = np.random.default_rng(7)
    z = rng.normal(size=(9, 50)) * np.array([[2, 1, 0.3, 0.2, 80, 5, 20, 0.3, 0.3]]).T
    got = np.array(rates.deriv_array(*z, k))
    for j in range(z.shape[1]):
        np.testing.assert_allclose(got[:, j], rates.deriv(*z[:, j], k), rtol=1e-14, atol=1e-15)
