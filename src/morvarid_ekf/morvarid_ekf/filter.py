"""The extended Kalman filter over the Fossen hull model (paper eq 8-9), pure numpy.

``HullEkf`` holds the state x (``model.StateLayout``), its covariance P, the filter
time and the thruster lag. Predict (eq 8): Euler sub-steps of ``model.ProcessModel``,
P^- = F P F^T + Q. Update (eq 9): Joseph form, gated by each sensor's chi-square test;
measurement models for GNSS position and velocity, compass, IMU and the paper's stacked
z. The covariance algebra runs in the numba kernels (``kernels.py``); the numpy path is
the test oracle and the fallback. Synchronous: ``estimator.Estimator`` handles
asynchronous and out-of-order events. Why it is arranged as it is, and where the time
goes: docs/design/ekf.md (filter.py).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_model.params import resolve_hull
from morvarid_model.rates import tau, thrust_lines
from morvarid_model.thrusters import ThrusterParams, Thrusters

from . import kernels
from .config import EkfConfig
from .model import PSI, ProcessModel, StateLayout, U, V, X, Y

TWO_PI = 2.0 * math.pi


class UpdateResult(NamedTuple):
    """Outcome of one measurement update."""

    accepted: bool
    nis: float  # squared Mahalanobis distance of the innovation
    innovation: np.ndarray
    dof: int


def _gain_terms(S: list[list[float]], nu: list[float]) -> tuple[list[float], float]:
    """S^-1 and S / 2, flat (row-major, one after the other), and nu^T S^-1 nu.

    Only the upper triangle of S is read, so S is taken as exactly symmetric (L H^T is
    symmetric only to rounding) and S^-1 comes out symmetric too. Closed form (adjugate)
    for 1x1, 2x2 and 3x3 in Python floats, exact to rounding and a fraction of
    ``numpy.linalg.inv``'s per-call overhead; larger S (the stacked option) use numpy.
    The gate is decided on these floats before any array is made.
    """
    m = len(nu)
    if m == 1:
        s = S[0][0]
        si = 1.0 / s
        return [si, 0.5 * s], nu[0] * nu[0] * si
    if m == 2:
        (a, b), (_, d) = S
        idet = 1.0 / (a * d - b * b)
        i00, i01, i11 = d * idet, -b * idet, a * idet
        p, q = nu
        nis = p * (i00 * p + i01 * q) + q * (i01 * p + i11 * q)
        hb = 0.5 * b
        return [i00, i01, i01, i11, 0.5 * a, hb, hb, 0.5 * d], nis
    if m == 3:
        (a, b, c), (_, e, f), (_, _, i) = S
        c00 = e * i - f * f
        c01 = f * c - b * i
        c02 = b * f - e * c
        idet = 1.0 / (a * c00 + b * c01 + c * c02)
        i00, i01, i02 = c00 * idet, c01 * idet, c02 * idet
        i11, i12, i22 = (a * i - c * c) * idet, (b * c - a * f) * idet, (a * e - b * b) * idet
        p, q, r = nu
        nis = (
            p * (i00 * p + i01 * q + i02 * r)
            + q * (i01 * p + i11 * q + i12 * r)
            + r * (i02 * p + i12 * q + i22 * r)
        )
        hb, hc, hf = 0.5 * b, 0.5 * c, 0.5 * f
        # fmt: off
        return [i00, i01, i02, i01, i11, i12, i02, i12, i22,  # S^-1
                0.5 * a, hb, hc, hb, 0.5 * e, hf, hc, hf, 0.5 * i], nis  # S / 2
        # fmt: on
    Sa = np.triu(np.array(S))
    Sa = Sa + np.triu(Sa, 1).T
    Si = np.linalg.inv(Sa)
    v = np.array(nu)
    return Si.ravel().tolist() + (0.5 * Sa).ravel().tolist(), float(v @ Si @ v)


def _cov2(cov) -> list[list[float]]:
    """A reported 2x2 covariance (array or nested sequence) as nested float lists."""
    return np.asarray(cov, dtype=float).reshape(2, 2).tolist()


try:  # LAPACK's Cholesky without numpy.linalg's per-call checks (about 5x less overhead)
    from scipy.linalg.lapack import dpotrf as _dpotrf

    def _cholesky(P: np.ndarray) -> np.ndarray | None:
        """Lower Cholesky factor of P (other triangle zeroed), None if P is not PD."""
        # (a, lower, clean) positional: f2py's keyword parsing costs as much as the
        # 11x11 factorisation; the input is copied (overwrite_a defaults to 0)
        c, info = _dpotrf(P, 1, 1)
        return c if info == 0 else None

except ImportError:  # pragma: no cover - scipy is present wherever filterpy is

    def _cholesky(P: np.ndarray) -> np.ndarray | None:
        try:
            return np.linalg.cholesky(P)
        except np.linalg.LinAlgError:
            return None


class HullEkf:
    """EKF state, covariance, time and thruster lag (see the module docstring)."""

    def __init__(self, cfg: EkfConfig | None = None):
        cfg = cfg or EkfConfig()
        cfg.validate()
        self.cfg = cfg
        bias = cfg.gnss_bias_mode in ("estimate", "consider")
        self.layout = StateLayout(cfg.disturbance_states, bias, cfg.water_current, cfg.thrust_bias)
        self.hull = resolve_hull(cfg.hull)
        lay = self.layout
        self.model = ProcessModel(
            self.hull,
            lay,
            q_position=cfg.q_position,
            q_heading=cfg.q_heading,
            q_nu=(cfg.q_surge, cfg.q_sway, cfg.q_yaw_rate),
            disturbance_sigma=tuple(cfg.disturbance_sigma),
            disturbance_tau=tuple(cfg.disturbance_tau),
            bias_sigma=cfg.gnss_bias_sigma,
            bias_tau=cfg.gnss_bias_tau,
            q_current=cfg.q_current,
            q_thrust_bias=tuple(cfg.q_thrust_bias),
        )
        self.thruster_params = ThrusterParams(
            max_thrust=cfg.thruster_max,
            reverse_ratio=cfg.thruster_reverse_ratio,
            time_constant=cfg.thruster_time_constant,
            deadband=cfg.thruster_deadband,
            misalignment=cfg.thruster_misalignment,
        )
        self.thrusters = Thrusters(self.thruster_params)
        self._lines = thrust_lines(self.hull, cfg.thruster_misalignment)  # eq 4 geometry
        n = lay.n
        self.n = n
        # measurement Jacobians of constant structure (never modified after this)
        self._H_pos = np.zeros((2, n))
        self._H_pos[0, X] = self._H_pos[1, Y] = 1.0
        if lay.b >= 0:
            self._H_pos[0, lay.b] = self._H_pos[1, lay.b + 1] = 1.0
        self._H_rate = np.zeros((1, n))
        self._H_rate[0, 5] = 1.0
        self._H_vel = np.zeros((2, n))  # template of h_gnss_velocity's H
        self._vel_idx = [PSI, U, V, n + PSI, n + U, n + V]
        self._consider = cfg.gnss_bias_mode == "consider"
        self._max_dt = cfg.max_predict_dt
        # per measurement dimension m: (flat, S^-1 view, S/2 view), see _update_rows
        self._gain_bufs: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._bias_var = cfg.gnss_bias_sigma**2
        self.x = np.zeros(n)
        self.P = np.eye(n)
        self.t: float | None = None
        self.cmd = (0.0, 0.0)
        self.pd_repairs = 0
        self.pd_checks = 0
        self._chol: np.ndarray | None = None  # lower Cholesky factor of ...
        self._chol_of: np.ndarray | None = None  # ... this P (see _set_checked_P)
        # the compiled covariance algebra (kernels.py), or None for the numpy path
        self._kern = kernels if (cfg.compiled and kernels.AVAILABLE) else None
        self._consider_b = lay.b if self._consider else -1
        self._R_cache: dict = {}  # small R matrices of repeated variances (IMU, compass)
        self._H_head = np.zeros((1, n))
        self._H_head[0, PSI] = 1.0
        if self._kern is not None:
            kernels.warm_up(n)

    @property
    def compiled(self) -> bool:
        """True when the covariance algebra runs in the numba kernels."""
        return self._kern is not None

    # ------------------------------------------------------------------ state
    @property
    def initialized(self) -> bool:
        return self.t is not None

    def initialize(self, t: float, x: np.ndarray, P: np.ndarray) -> None:
        """Set the state, covariance and time directly (thrusters keep their lag state)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        P = np.asarray(P, dtype=float)
        if x.shape != (self.n,) or P.shape != (self.n, self.n):
            raise ValueError(f"state must have {self.n} elements and P be {self.n}x{self.n}")
        self.x = x.copy()
        self.P = 0.5 * (P + P.T)
        self.t = float(t)

    def default_prior(self) -> tuple[np.ndarray, np.ndarray]:
        """Zero state and the configured prior covariance (position, heading wide)."""
        cfg, lay = self.cfg, self.layout
        x = np.zeros(self.n)
        var = np.zeros(self.n)
        var[X] = var[Y] = cfg.init_position_sigma**2
        var[PSI] = math.pi**2
        var[U] = var[V] = cfg.init_speed_sigma**2
        var[5] = cfg.init_yaw_rate_sigma**2
        if lay.d >= 0:
            var[lay.d : lay.d + 3] = np.array(cfg.disturbance_sigma) ** 2
        if lay.b >= 0:
            var[lay.b : lay.b + 2] = self._bias_var
        if lay.c >= 0:
            var[lay.c : lay.c + 2] = cfg.init_current_sigma**2
        if lay.k >= 0:
            var[lay.k : lay.k + 3] = np.array(cfg.init_thrust_bias_sigma) ** 2
        return x, np.diag(var)

    def snapshot(self) -> tuple:
        """Everything the filter needs to be rewound to this point (for re-filtering)."""
        th = self.thrusters
        return (
            self.t,
            self.x.copy(),
            self.P.copy(),
            self.cmd,
            (th.t_port, th.t_stbd, th.mean_port, th.mean_stbd),
        )

    def restore(self, snap: tuple) -> None:
        t, x, P, cmd, thr = snap
        self.t = t
        self.x = x.copy()
        self.P = P.copy()
        self.cmd = cmd
        th = self.thrusters
        th.t_port, th.t_stbd, th.mean_port, th.mean_stbd = thr

    # ------------------------------------------------------------------ inputs
    def set_command(self, port: float, stbd: float) -> None:
        """Thrust commands (N) held from the filter time on (the VRX convention)."""
        self.cmd = (float(port), float(stbd))

    def _tau(self, tp: float, ts: float) -> tuple[float, float, float, float]:
        """Eq 4 with ENU signs and the configured misalignment (``thrust_to_tau``),
        and the total thrust T_p + T_s as a fourth element (the thrust-line bias
        states act in proportion to it, ``model.ProcessModel``)."""
        return (*tau(tp, ts, self._lines), tp + ts)

    def tau_now(self) -> tuple[float, float, float, float]:
        """Force of the thrusters' actual (lagged) thrust at the filter time."""
        return self._tau(self.thrusters.t_port, self.thrusters.t_stbd)

    # ------------------------------------------------------------------ predict
    def predict(self, t: float) -> None:
        """Propagate state and covariance to time ``t`` (>= the filter time)."""
        if self.t is None:
            raise RuntimeError("predict() before initialize()")
        dt = t - self.t
        if dt <= 0.0:
            if dt < 0.0:
                raise ValueError(f"predict to {t} before the filter time {self.t}")
            return
        if dt <= self._max_dt:  # the usual case (the IMU at >= 1 / max_predict_dt)
            steps, h = 1, dt
        else:
            steps = math.ceil(dt / self.cfg.max_predict_dt - 1e-9)
            h = dt / steps
        x, P = self.x, self.P
        # the Cholesky factor of P from the last update's check, if P is still that one
        c = self._chol if self._chol_of is P else None
        plain = False
        th = self.thrusters
        cp, cs = self.cmd
        step = self.model.step
        tau = self._tau
        kern = self._kern
        for _ in range(steps):
            th.step(cp, cs, h)
            x, F, Q = step(x, tau(th.mean_port, th.mean_stbd), h)
            if kern is not None:  # the same two forms, compiled (exactly symmetric)
                q = self.model.discrete_q(h)
                if c is not None:
                    P = kern.predict_factor(F, c, q)
                    c = None
                else:
                    P = kern.predict_plain(F, P, q)
                continue
            if c is not None:
                # P = C C^T: F P F^T = (F C)(F C)^T, and numpy's dot of an array with
                # its own transpose is BLAS syrk with the triangle mirrored: exactly
                # symmetric (and PSD) by construction, no symmetrisation needed
                G = F.dot(c)
                P = G.dot(G.T)
                c = None
            else:
                P = F.dot(P).dot(F.T)  # a new array: self.P (held by callers) is not touched
                plain = True
            P += Q
        psi = x.item(PSI)
        if not -math.pi <= psi < math.pi:
            x[PSI] = wrap_pi(psi)
        self.x = x
        if plain and kern is None:  # F P F^T + Q is symmetric only to rounding: make it exact
            P = P + P.T
            P *= 0.5
        self.P = P
        self.t = t

    # ------------------------------------------------------------------ update
    def update(
        self,
        z: np.ndarray,
        hx: np.ndarray,
        H: np.ndarray,
        R: np.ndarray,
        gate: float,
        angle_rows: tuple[int, ...] = (),
    ) -> UpdateResult:
        """Generic gated Joseph-form update with measurement z, prediction hx and H.

        ``angle_rows`` are the rows of the innovation wrapped to [-pi, pi). The Joseph
        form P+ = (I - K H) P (I - K H)^T + K R K^T is evaluated in the algebraically
        identical (for any K) form P + N + N^T with N = K G^T, G = K S / 2 - P H^T,
        S = H P H^T + R: half the matrix products, and exactly symmetric in floating
        point (N + N^T is bitwise symmetric), so no symmetrisation step is needed.
        Positive definiteness is checked by a Cholesky factorisation after every
        accepted update and repaired if it fails (counted).

        The per-sensor ``update_*`` methods do the same with the sparsity of their H
        (see the module docstring); this form takes any dense H (the stacked option).
        """
        nu = (np.asarray(z, dtype=float) - hx).tolist()
        for i in angle_rows:
            nu[i] = wrap_pi(nu[i])
        if self._kern is not None:
            return self._kernel_update(H, np.asarray(R, dtype=float), nu, gate)
        L = H.dot(self.P)
        S = (L.dot(H.T) + R).tolist()
        return self._update_rows(L, S, nu, gate)

    def _kernel_update(self, H: np.ndarray, R: np.ndarray, nu: list[float], gate: float):
        """The gated Joseph update in one compiled call (``kernels.update``)."""
        nu_a = np.array(nu)
        ok, nis, x, P, c, pd = self._kern.update(
            self.P, self.x, H, R, nu_a, gate, self._consider_b, PSI
        )
        if not ok:
            return UpdateResult(False, nis, nu_a, len(nu))
        self.x = x
        self._store_checked_P(P, c if pd else None)  # the kernel did the Cholesky check
        return UpdateResult(True, nis, nu_a, len(nu))

    def _diag_R(self, *var: float) -> np.ndarray:
        """diag(var) as an array, cached (sensors repeat the same variances)."""
        R = self._R_cache.get(var)
        if R is None:
            if len(self._R_cache) > 256:
                self._R_cache.clear()
            R = self._R_cache[var] = np.diag(np.array(var, dtype=float))
        return R

    def _update_rows(
        self, L: np.ndarray, S: list[list[float]], nu: list[float], gate: float
    ) -> UpdateResult:
        """The gated Joseph update from L = H P (m x n), S and nu (lists; S's upper
        triangle is used).

        Works with the transposes K^T = S^-1 L and G^T = S K^T / 2 - L (S and P are
        symmetric), so every product is of C-contiguous rows; L may be a view of P.
        S^-1 and S / 2 go into one preallocated buffer per m (one list-to-array copy,
        views fixed at construction) instead of two fresh arrays.
        """
        m = len(nu)
        vals, nis = _gain_terms(S, nu)
        if not (nis <= gate):  # also rejects NaN
            return UpdateResult(False, nis, np.array(nu), m)
        bufs = self._gain_bufs.get(m)
        if bufs is None:
            flat = np.empty(2 * m * m)
            bufs = self._gain_bufs[m] = (
                flat,
                flat[: m * m].reshape(m, m),
                flat[m * m :].reshape(m, m),
            )
        flat, Si, Sh = bufs
        flat[:] = vals
        Kt = Si.dot(L)
        if self._consider:
            b = self.layout.b
            Kt[:, b : b + 2] = 0.0
        nu_a = np.array(nu)
        x = nu_a.dot(Kt)  # K nu
        x += self.x
        Gt = Sh.dot(Kt)
        Gt -= L
        N = Kt.T.dot(Gt)
        psi = x.item(PSI)
        if not -math.pi <= psi < math.pi:
            x[PSI] = wrap_pi(psi)
        self.x = x
        P = N + N.T  # bitwise symmetric ...
        P += self.P  # ... and so is P + it (a new array: the old P is not touched)
        self._set_checked_P(P)
        return UpdateResult(True, nis, nu_a, m)

    def _set_checked_P(self, P: np.ndarray) -> bool:
        """Store P after its Cholesky check (repaired if it fails); True if it was PD.

        The factor is kept with the P it belongs to: the next ``predict`` propagates it
        (see there) instead of P, as long as ``self.P`` is still that very array (the
        filter never modifies P in place; a new P, from ``initialize``, ``restore`` or an
        assignment, simply is not the one the factor belongs to).
        """
        return self._store_checked_P(P, _cholesky(P))

    def _store_checked_P(self, P: np.ndarray, c: np.ndarray | None) -> bool:
        """Store P with the result of its Cholesky check: its lower factor ``c``, or None
        when P is not PD (then repaired, counted); True if it was PD."""
        self.P = P
        self.pd_checks += 1
        self._chol, self._chol_of = c, P
        if c is None:
            self._repair()
            return False
        return True

    def _repair(self) -> None:
        """Clip P's eigenvalues to ``pd_min_eig`` (counted in ``pd_repairs``)."""
        w, Q = np.linalg.eigh(self.P)
        w = np.maximum(w, self.cfg.pd_min_eig)
        P = (Q * w) @ Q.T
        self.P = 0.5 * (P + P.T)
        self.pd_repairs += 1

    def check_pd(self) -> bool:
        """Check P now (symmetrise, Cholesky); repair it if needed. True if it was PD."""
        return self._set_checked_P(0.5 * (self.P + self.P.T))

    # ------------------------------------------------------------------ sensors
    def gnss_white_cov(self, cov: np.ndarray | None) -> np.ndarray:
        """R of a fix: the white part of the receiver's error.

        ``cov`` is the 2x2 ENU covariance the receiver reports (its total error, GST),
        or None for the configured ``gnss_white_sigma``. With the bias modelled as a
        state (estimate/consider) its variance is taken out of the reported one, down
        to ``gnss_min_white_fraction`` of it; in "white" mode the bias variance is
        added to the configured white noise instead (and a reported total is used as
        is): the bias then counts as white noise, which is what makes that mode
        overconfident.
        """
        return np.array(self._gnss_white(cov))

    def _gnss_white(self, cov: np.ndarray | None) -> list[list[float]]:
        """``gnss_white_cov`` as nested lists (what the update uses)."""
        cfg = self.cfg
        white_mode = self.layout.b < 0
        if cov is None:
            var = cfg.gnss_white_sigma**2 + (self._bias_var if white_mode else 0.0)
            return [[var, 0.0], [0.0, var]]
        R = _cov2(cov)
        if white_mode:
            return R
        f = cfg.gnss_min_white_fraction
        for i in range(2):
            R[i][i] = max(R[i][i] - self._bias_var, f * R[i][i])
        return R

    def h_gnss_position(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted fix and its (constant) H: x + b_e, y + b_n (without bias: x, y)."""
        x = self.x
        b = self.layout.b
        if b >= 0:
            return np.array([x[X] + x[b], x[Y] + x[b + 1]]), self._H_pos
        return x[0:2].copy(), self._H_pos

    def update_gnss_position(self, e: float, n: float, cov=None) -> UpdateResult:
        """GNSS fix in map ENU (m); ``cov`` the receiver's 2x2 total covariance or None.

        H = [e_x + e_b_e; e_y + e_b_n]: L = H P is the x, y rows of P plus its bias rows,
        and S = L H^T the matching columns of L.
        """
        R = self._gnss_white(cov)
        xs = self.x.tolist()
        P = self.P
        b = self.layout.b
        if b >= 0:
            nu = [e - (xs[X] + xs[b]), n - (xs[Y] + xs[b + 1])]
        else:
            nu = [e - xs[X], n - xs[Y]]
        if self._kern is not None:
            return self._kernel_update(self._H_pos, np.array(R), nu, self.cfg.gate_gnss)
        if b >= 0:
            L = P[X : Y + 1] + P[b : b + 2]
            l0, l1 = L.tolist()
            s00, s01, s11 = l0[X] + l0[b], l0[Y] + l0[b + 1], l1[Y] + l1[b + 1]
        else:
            L = P[X : Y + 1]
            (s00, s01), (_, s11) = P[X : Y + 1, X : Y + 1].tolist()
        S = [[s00 + R[0][0], s01 + R[0][1]], [s01 + R[1][0], s11 + R[1][1]]]
        return self._update_rows(L, S, nu, self.cfg.gate_gnss)

    def h_gnss_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted ENU velocity over ground R(psi) [u, v] and its H (a new array)."""
        psi, u, v = self.x[PSI : V + 1].tolist()
        c, s = math.cos(psi), math.sin(psi)
        H = self._H_vel.copy()
        H.put(self._vel_idx, [-u * s - v * c, c, -s, u * c - v * s, s, c])
        return np.array([u * c - v * s, u * s + v * c]), H

    def update_gnss_velocity(self, ve: float, vn: float, cov=None) -> UpdateResult:
        """GNSS velocity over ground, ENU m/s; ``cov`` 2x2 or None for the config.

        H is non-zero only in the psi, u, v columns (the 2 x 3 block ``Hs``): L = H P
        is ``Hs`` times the psi, u, v rows of P, S = L H^T its psi, u, v columns times
        ``Hs``^T.
        """
        if cov is None:
            var = self.cfg.gnss_vel_sigma**2
            R = [[var, 0.0], [0.0, var]]
        else:
            R = _cov2(cov)
        if self._kern is not None:
            hx, H = self.h_gnss_velocity()
            e_hat, n_hat = hx.tolist()
            nu = [ve - e_hat, vn - n_hat]
            return self._kernel_update(H, np.array(R), nu, self.cfg.gate_gnss_vel)
        psi, u, v = self.x[PSI : V + 1].tolist()
        c, s = math.cos(psi), math.sin(psi)
        a0, a1, a2 = -u * s - v * c, c, -s  # d(v_e)/d(psi, u, v)
        b0, b1, b2 = u * c - v * s, s, c  # d(v_n)/d(psi, u, v)
        L = np.array(((a0, a1, a2), (b0, b1, b2))).dot(self.P[PSI : V + 1])
        (p0, p1, p2), (q0, q1, q2) = L[:, PSI : V + 1].tolist()
        s00 = p0 * a0 + p1 * a1 + p2 * a2 + R[0][0]
        s01 = p0 * b0 + p1 * b1 + p2 * b2 + R[0][1]
        s11 = q0 * b0 + q1 * b1 + q2 * b2 + R[1][1]
        S = [[s00, s01], [s01, s11]]
        nu = [ve - (u * c - v * s), vn - (u * s + v * c)]
        return self._update_rows(L, S, nu, self.cfg.gate_gnss_vel)

    def update_heading(self, yaw: float, var: float | None = None) -> UpdateResult:
        """Compass yaw (rad, ENU, 0 = East, CCW+); innovation wrapped."""
        if var is None:
            var = self.cfg.compass_sigma**2
        nu = [wrap_pi(yaw - self.x.item(PSI))]
        if self._kern is not None:
            return self._kernel_update(self._H_head, self._diag_R(var), nu, self.cfg.gate_compass)
        # H = e_psi: L = H P is the psi row of P (a view), S = P[psi, psi] + var
        S = [[self.P.item(PSI, PSI) + var]]
        return self._update_rows(self.P[PSI : PSI + 1], S, nu, self.cfg.gate_compass)

    def h_imu(self, with_accel: bool) -> tuple[np.ndarray, np.ndarray]:
        """Predicted [r] or [r, a_x, a_y] and its H (the gyro row first)."""
        if not with_accel:
            return self.x[5:6].copy(), self._H_rate
        ax, ay, H = self.model.body_accel(self.x, self.tau_now())
        return np.array([self.x[5], ax, ay]), H

    def update_imu(
        self,
        yaw_rate: float,
        ax: float | None = None,
        ay: float | None = None,
        var_rate: float | None = None,
        var_accel: float | None = None,
    ) -> UpdateResult:
        """IMU yaw rate (rad/s, FLU z) and, optionally, horizontal specific force (m/s^2).

        Gyro only: H = e_r, a one-state update. With the accelerations H is
        ``model.ProcessModel.body_accel``'s dense 3 x n (hull, disturbance and current
        columns), so L = H P is one product; R is diagonal and added to S as floats.
        """
        cfg = self.cfg
        if var_rate is None:
            var_rate = cfg.gyro_sigma**2
        x, P = self.x, self.P
        r_hat = x.item(5)
        kern = self._kern
        if not (cfg.use_accelerometer and ax is not None and ay is not None):
            if kern is not None:
                R = self._diag_R(var_rate)
                return self._kernel_update(self._H_rate, R, [yaw_rate - r_hat], cfg.gate_compass)
            # H = e_r: L is the r row of P (a view), S = P[r, r] + var_rate
            S = [[P.item(5, 5) + var_rate]]
            return self._update_rows(P[5:6], S, [yaw_rate - r_hat], cfg.gate_compass)
        if var_accel is None:
            var_accel = cfg.accel_sigma**2
        th = self.thrusters
        ax_hat, ay_hat, H = self.model.body_accel(x, self._tau(th.t_port, th.t_stbd))
        nu = [yaw_rate - r_hat, ax - ax_hat, ay - ay_hat]
        if kern is not None:
            R = self._diag_R(var_rate, var_accel, var_accel)
            return self._kernel_update(H, R, nu, cfg.gate_imu)
        L = H.dot(P)
        S = L.dot(H.T).tolist()
        S[0][0] += var_rate
        S[1][1] += var_accel
        S[2][2] += var_accel
        return self._update_rows(L, S, nu, cfg.gate_imu)

    def update_stacked(
        self,
        e: float,
        n: float,
        yaw: float,
        u_m: float,
        v_m: float,
        r_m: float,
        R_base: np.ndarray,
    ) -> UpdateResult:
        """The paper's eq 9 update: z = [x, y, psi, u/T, v/T, r], H = diag(1,1,1,1/T,1/T,1).

        ``u_m``, ``v_m`` are body velocities (m/s) and ``R_base`` the 6x6 covariance of
        [e, n, yaw, u_m, v_m, r_m] in those units. The paper's velocity channels are
        per-step quantities (the velocity divided by the step T), so the measurement
        and its covariance are scaled by 1/T and 1/T^2; with R scaled consistently the
        1/T is a change of units and the posterior does not depend on T (a test checks
        it). With the bias modelled, the position rows also carry the bias columns.
        """
        T = self.cfg.stacked_t
        lay = self.layout
        Hd = np.zeros((6, self.n))
        for i, col in enumerate((X, Y, PSI, U, V, 5)):
            Hd[i, col] = 1.0
        Hd[3, U] = Hd[4, V] = 1.0 / T
        if lay.b >= 0:
            Hd[0, lay.b] = Hd[1, lay.b + 1] = 1.0
        scale = np.array([1.0, 1.0, 1.0, 1.0 / T, 1.0 / T, 1.0])
        z = np.array([e, n, yaw, u_m, v_m, r_m]) * scale
        R = np.asarray(R_base, dtype=float) * np.outer(scale, scale)
        hx = Hd @ self.x
        return self.update(z, hx, Hd, R, self.cfg.gate_stacked, angle_rows=(2,))

    # ------------------------------------------------------------------ re-init
    def reset_position(self, e: float, n: float) -> None:
        """Forget the position (cross-covariances zeroed, variance back to the prior)."""
        lay = self.layout
        x = self.x
        b = (x[lay.b], x[lay.b + 1]) if lay.b >= 0 else (0.0, 0.0)
        x[X], x[Y] = e - b[0], n - b[1]
        self._forget((X, Y), self.cfg.init_position_sigma**2)

    def reset_heading(self, yaw: float) -> None:
        """Forget the heading (variance back to pi^2, cross-covariances zeroed)."""
        self.x[PSI] = wrap_pi(yaw)
        self._forget((PSI,), math.pi**2)

    def _forget(self, idx, var: float) -> None:
        P = self.P.copy()  # a new P (never in place: see _set_checked_P)
        self.P = P
        for i in idx:
            P[i, :] = 0.0
            P[:, i] = 0.0
            P[i, i] = var
