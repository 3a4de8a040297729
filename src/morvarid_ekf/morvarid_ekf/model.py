"""Discrete process model of the EKF: the Fossen hull of eq 2 + 5 plus augmented states.

State [x, y, psi, u, v, r] (eq 8's x_k) with optional disturbance d, GNSS bias b,
water current c and thrust-line bias k. Rates from ``morvarid_model.rates`` (eq 2 + 5
and their analytic partials, shared with the simulator); tau from eq 4. ``step`` is one
explicit Euler step (eq 8) and returns the exact Jacobian F of that discrete map;
``discrete_q`` the process noise. Plain floats, not numpy (per-call cost at 6..13
states). Layout, equations and the speed choices: docs/design/ekf.md (model.py).
"""

from __future__ import annotations

import math

import numpy as np
from morvarid_model.params import HullParams
from morvarid_model.rates import hull_coeffs, rates, still_water_rates

X, Y, PSI, U, V, R = range(6)


class StateLayout:
    """Indices of the optional state blocks (-1 when a block is absent)."""

    def __init__(
        self,
        disturbance: bool = True,
        bias: bool = True,
        current: bool = False,
        thrust_bias: bool = False,
    ):
        n = 6
        self.d = self.b = self.c = self.k = -1
        names = ["x", "y", "psi", "u", "v", "r"]
        if disturbance:
            self.d = n
            n += 3
            names += ["d_u", "d_v", "d_r"]
        if bias:
            self.b = n
            n += 2
            names += ["b_e", "b_n"]
        if current:
            self.c = n
            n += 2
            names += ["c_e", "c_n"]
        if thrust_bias:
            self.k = n
            n += 3
            names += ["k_u", "k_v", "k_r"]
        self.n = n
        self.names = tuple(names)

    def __repr__(self) -> str:
        return f"StateLayout({', '.join(self.names)})"


class ProcessModel:
    """Discrete EKF model ``x+ = phi(x, tau, h)`` with its Jacobian F and noise Q."""

    def __init__(
        self,
        hull: HullParams,
        layout: StateLayout,
        q_position: float = 1e-4,
        q_heading: float = 1e-6,
        q_nu=(1e-4, 1e-4, 1e-5),
        disturbance_sigma=(0.02, 0.01, 0.005),
        disturbance_tau=(10.0, 10.0, 10.0),
        bias_sigma: float = 0.2,
        bias_tau: float = 600.0,
        q_current: float = 1e-6,
        q_thrust_bias=(0.0, 0.0, 0.0),
    ):
        self.hull = hull
        self.layout = layout
        self.k = hull_coeffs(hull)
        n = layout.n
        self.n = n
        self._qc = (q_position, q_position, q_heading, *q_nu)
        self._dsig = tuple(float(s) for s in disturbance_sigma)
        self._dtau = tuple(float(t) for t in disturbance_tau)
        self._bsig = float(bias_sigma)
        self._btau = float(bias_tau)
        self._qcur = float(q_current)
        self._has_c = layout.c >= 0
        self._qk = tuple(float(q) for q in q_thrust_bias)
        self._has_k = layout.k >= 0
        kk = layout.k
        self._xt = float(hull.thruster_x)
        # F entries of the thrust-line states: u' by k_u, v' by k_v, r' by k_v and k_r
        self._k_idx = (
            np.array([U * n + kk, V * n + kk + 1, R * n + kk + 1, R * n + kk + 2], dtype=np.intp)
            if self._has_k
            else None
        )
        self._qdiag = np.zeros(n)
        self._gm: tuple[float, ...] = ()  # e^{-h/tau} of the GM states (d then b)
        # window of h the cached constants are valid for (empty until the first step)
        self._h_lo, self._h_hi = math.inf, -math.inf
        self._tol = 1e-12
        # flat indices of the F entries that depend on the state (hull rows); in still
        # water the nu rows do not depend on psi (see ``still_water_rates``)
        d, c = layout.d, layout.c
        idx = [X * n + PSI, X * n + U, X * n + V, Y * n + PSI, Y * n + U, Y * n + V]
        cols = [PSI, U, V, R, c, c + 1] if self._has_c else [U, V, R]
        for row in (U, V, R):
            idx += [row * n + col for col in cols]
        self._idx = np.array(idx, dtype=np.intp)
        self._const_idx = [PSI * n + R]
        if d >= 0:
            self._const_idx += [U * n + d, V * n + d + 1, R * n + d + 2]
        self._const_idx = np.array(self._const_idx, dtype=np.intp)
        # IMU Jacobian [r; a_x; a_y]: constant entries preset, state-dependent ones by index
        Hi = np.zeros((3, n))
        Hi[0, R] = 1.0
        if d >= 0:
            Hi[1, d] = Hi[2, d + 1] = 1.0
        self._H_imu = Hi
        if self._has_c:
            imu_idx = [n + PSI, n + U, n + V, n + R, 2 * n + PSI, 2 * n + U, 2 * n + V]
            imu_idx += [2 * n + R, n + c, n + c + 1, 2 * n + c, 2 * n + c + 1]
        else:
            imu_idx = [n + U, n + V, n + R, 2 * n + U, 2 * n + V, 2 * n + R]
        self._imu_idx = np.array(imu_idx, dtype=np.intp)

    # ------------------------------------------------------------ constants per step h
    def _prepare(self, h: float) -> None:
        lay = self.layout
        n = self.n
        F0 = np.eye(n)
        q = np.zeros(n)
        q[:6] = np.array(self._qc) * h
        gm = []
        if lay.d >= 0:
            for i in range(3):
                a = math.exp(-h / self._dtau[i])
                F0[lay.d + i, lay.d + i] = a
                q[lay.d + i] = self._dsig[i] ** 2 * (1.0 - a * a)
                gm.append(a)
        if lay.b >= 0:
            a = math.exp(-h / self._btau)
            for i in range(2):
                F0[lay.b + i, lay.b + i] = a
                q[lay.b + i] = self._bsig**2 * (1.0 - a * a)
            gm.append(a)
        if lay.c >= 0:
            q[lay.c] = q[lay.c + 1] = self._qcur * h
        if lay.k >= 0:
            q[lay.k : lay.k + 3] = np.array(self._qk) * h
        F0.flat[self._const_idx] = h
        self._F0 = F0
        self._qdiag = q
        self._Q = np.diag(q)
        self._gm = tuple(gm)
        # event stamps make h = 0.02 come out as 0.020000000000000018 and so on: reuse
        # the constants when h agrees to 1e-12 relative (far below any effect on them)
        self._h_lo = h - self._tol * h
        self._h_hi = h + self._tol * h

    def discrete_q(self, h: float) -> np.ndarray:
        """Diagonal of the discrete process noise Q(h) (exact for the GM states)."""
        if not self._h_lo <= h <= self._h_hi:
            self._prepare(h)
        return self._qdiag

    def step(self, x: np.ndarray, tau, h: float):
        """One Euler step: returns (x+, F, Q) for state ``x`` and held force ``tau``.

        ``tau`` = (tau_u, tau_v, tau_r) in N, N, N m (eq 4). ``F`` is the exact Jacobian
        of the returned x+ with respect to x (a new array); ``Q`` the (diagonal)
        discrete process noise matrix Q(h), shared between calls: do not modify it.
        """
        if not self._h_lo <= h <= self._h_hi:
            self._prepare(h)
        lay = self.layout
        new = x.tolist()  # a fresh list: becomes x+
        psi, u, v, r = new[2], new[3], new[4], new[5]
        if self._has_k:
            tau, _ = self._biased_tau(new, tau)
        if self._has_c:
            ce, cn = new[lay.c], new[lay.c + 1]
            xd, yd, ud, vd, rd, Ju, Jv, Jr = rates(
                psi, u, v, r, tau[0], tau[1], tau[2], ce, cn, self.k
            )
            c = math.cos(psi)
            s = math.sin(psi)
            hJ = [h * j for j in Ju + Jv + Jr]
            hJ[1] += 1.0
            hJ[8] += 1.0
            hJ[15] += 1.0
        else:
            c, s, xd, yd, ud, vd, rd, uu, uv, ur, vu, vv, vr, ru, rv, rr = still_water_rates(
                psi, u, v, r, tau[0], tau[1], tau[2], self.k
            )
            hJ = [
                1.0 + h * uu,
                h * uv,
                h * ur,
                h * vu,
                1.0 + h * vv,
                h * vr,
                h * ru,
                h * rv,
                1.0 + h * rr,
            ]
        d = lay.d
        if d >= 0:
            ud += new[d]
            vd += new[d + 1]
            rd += new[d + 2]
        new[0] += h * xd
        new[1] += h * yd
        new[2] += h * r
        new[3] += h * ud
        new[4] += h * vd
        new[5] += h * rd
        gm = self._gm
        k = 0
        if d >= 0:
            new[d] *= gm[0]
            new[d + 1] *= gm[1]
            new[d + 2] *= gm[2]
            k = 3
        b = lay.b
        if b >= 0:
            new[b] *= gm[k]
            new[b + 1] *= gm[k]
        hc = h * c
        hs = h * s
        F = self._F0.copy()
        F.put(self._idx, [-h * yd, hc, -hs, h * xd, hs, hc, *hJ])
        if self._has_k:
            total = tau[3]
            im11, im22, im33 = self.k[0], self.k[1], self.k[2]
            ht = h * total
            F.put(self._k_idx, [ht * im11, ht * im22, ht * self._xt * im33, ht * im33])
        return np.array(new), F, self._Q

    def _biased_tau(self, xs: list, tau):
        """tau plus the thrust-line bias states' force, (tu, tv, tr, T) and T.

        ``tau`` must carry the total thrust T = T_p + T_s as its fourth element
        (``filter.HullEkf._tau`` does).
        """
        kk = self.layout.k
        total = tau[3]
        ku, kv, kr = xs[kk], xs[kk + 1], xs[kk + 2]
        tv = total * kv
        return (
            tau[0] + total * ku,
            tau[1] + tv,
            tau[2] + self._xt * tv + total * kr,
            total,
        ), total

    def body_accel(self, x: np.ndarray, tau):
        """Specific force of the IMU in the body (FLU) plane and its Jacobian rows.

        The accelerometer measures the inertial acceleration of the hull (gravity
        removed by the level-boat assumption of 3 DOF); for a body frame rotating at r
        with nu over ground, a = nu' + omega x nu: a_x = u' - r v, a_y = v' + r u.
        Returns ``(ax, ay, H)`` with H the 3 x n Jacobian of [r, a_x, a_y] (gyro row
        first, as ``filter.HullEkf.update_imu`` stacks them; a new array).
        """
        lay = self.layout
        xs = x.tolist()
        psi, u, v, r = xs[2], xs[3], xs[4], xs[5]
        if self._has_k:
            tau, _ = self._biased_tau(xs, tau)
        if self._has_c:
            ce, cn = xs[lay.c], xs[lay.c + 1]
            _, _, ud, vd, _, Ju, Jv, _ = rates(psi, u, v, r, tau[0], tau[1], tau[2], ce, cn, self.k)
            vals = [Ju[0], Ju[1], Ju[2] - r, Ju[3] - v, Jv[0], Jv[1] + r, Jv[2], Jv[3] + u]
            vals += [Ju[4], Ju[5], Jv[4], Jv[5]]
        else:
            _, _, _, _, ud, vd, _, uu, uv, ur, vu, vv, vr, _, _, _ = still_water_rates(
                psi, u, v, r, tau[0], tau[1], tau[2], self.k
            )
            vals = [uu, uv - r, ur - v, vu + r, vv, vr + u]
        if lay.d >= 0:
            ud += xs[lay.d]
            vd += xs[lay.d + 1]
        H = self._H_imu.copy()
        H.put(self._imu_idx, vals)
        if self._has_k:
            kk = lay.k
            H[1, kk] = tau[3] * self.k[0]
            H[2, kk + 1] = tau[3] * self.k[1]
        return ud - r * v, vd + r * u, H
