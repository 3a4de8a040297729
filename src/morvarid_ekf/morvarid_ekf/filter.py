"""The extended Kalman filter over the Fossen hull model (paper eq 8-9), pure numpy.

``HullEkf`` holds the state x (``model.StateLayout``), its covariance P, the filter time
and the thruster lag; it predicts with ``model.ProcessModel`` and updates with one
measurement model per sensor:

- GNSS position  z = [x + b_e, y + b_n] + w        (ENU, after pymap3d at the node edge)
- GNSS velocity  z = R(psi) [u, v] + w             (ENU velocity over ground, SOG/COG)
- compass        z = psi + w                       (innovation wrapped to [-pi, pi))
- IMU            z = [r, u' - r v, v' + r u] + w   (gyro z and horizontal specific
                                                    force, FLU; accelerations optional)
- paper stacked  z = [x, y, psi, u/T, v/T, r]      (eq 9's H = diag(1,1,1,1/T,1/T,1);
                                                    option, not the default)

Predict (eq 8): x^- = phi(x^+, tau, h) in Euler sub-steps h <= ``max_predict_dt`` with
tau from the thrust commands through the thruster lag (``morvarid_model.thrusters``,
the same model as the simulator) and eq 4; P^- = F P F^T + Q with F the exact Jacobian
of the discrete step.

Update (eq 9) in Joseph form, K = P H^T S^-1, S = H P H^T + R,
P+ = (I - K H) P (I - K H)^T + K R K^T, which stays valid for any gain (it is what
makes the Schmidt "consider" option correct: the bias rows of K are zeroed); it is
evaluated as P + N + N^T (see ``HullEkf.update``), the same expression with half the
matrix products. Before the update the innovation's squared Mahalanobis distance
nu^T S^-1 nu is compared with the sensor's chi-square gate; a rejected measurement
leaves x and P untouched.

P is exactly symmetric after every update (by construction) and every prediction
(symmetrised), and checked by a Cholesky factorisation (LAPACK dpotrf) after every
update; if that fails P is repaired by clipping its eigenvalues to ``pd_min_eig`` and
the repair is counted in ``pd_repairs``. In normal operation the count stays 0 (tests
check it).

The filter itself is synchronous: it must be fed in time order. Asynchronous
sensors, out-of-order messages, initialisation, time-outs and re-initialisation live
in ``estimator.Estimator``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from morvarid_model.params import HULLS
from morvarid_model.thrusters import ThrusterParams, Thrusters

from .config import EkfConfig
from .model import PSI, ProcessModel, StateLayout, U, V, X, Y

TWO_PI = 2.0 * math.pi


def wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi) (scalar form of ``morvarid_model.dynamics.wrap_angle``)."""
    return (a + math.pi) % TWO_PI - math.pi


class UpdateResult(NamedTuple):
    """Outcome of one measurement update."""

    accepted: bool
    nis: float  # squared Mahalanobis distance of the innovation
    innovation: np.ndarray
    dof: int


def _inv_nis(S: np.ndarray, nu: list[float]) -> tuple[np.ndarray, float]:
    """(S^-1, nu^T S^-1 nu) for an innovation covariance S and innovation ``nu``.

    Closed form (adjugate) for 1x1, 2x2 and 3x3, exact to rounding and a fraction of
    ``numpy.linalg.inv``'s per-call overhead; larger S (the stacked option) use numpy.
    """
    m = len(nu)
    if m == 1:
        si = 1.0 / S[0, 0]
        return np.array([[si]]), nu[0] * nu[0] * si
    if m == 2:
        (a, b), (c, d) = S.tolist()
        det = a * d - b * c
        p, q = nu
        nis = (d * p * p - (b + c) * p * q + a * q * q) / det
        return np.array([[d / det, -b / det], [-c / det, a / det]]), nis
    if m == 3:
        (a, b, c), (d, e, f), (g, h, i) = S.tolist()
        A = e * i - f * h
        B = f * g - d * i
        C = d * h - e * g
        det = a * A + b * B + c * C
        Si = [
            [A / det, (c * h - b * i) / det, (b * f - c * e) / det],
            [B / det, (a * i - c * g) / det, (c * d - a * f) / det],
            [C / det, (b * g - a * h) / det, (a * e - b * d) / det],
        ]
        p, q, r = nu
        nis = (
            p * (Si[0][0] * p + Si[0][1] * q + Si[0][2] * r)
            + q * (Si[1][0] * p + Si[1][1] * q + Si[1][2] * r)
            + r * (Si[2][0] * p + Si[2][1] * q + Si[2][2] * r)
        )
        return np.array(Si), nis
    Si = np.linalg.inv(S)
    v = np.array(nu)
    return Si, float(v @ Si @ v)


try:  # LAPACK's Cholesky without numpy.linalg's per-call checks (about 4x less overhead)
    from scipy.linalg.lapack import dpotrf as _dpotrf

    def _is_pd(P: np.ndarray) -> bool:
        return _dpotrf(P, lower=1, clean=0, overwrite_a=0)[1] == 0

except ImportError:  # pragma: no cover - scipy is present wherever filterpy is

    def _is_pd(P: np.ndarray) -> bool:
        try:
            np.linalg.cholesky(P)
            return True
        except np.linalg.LinAlgError:
            return False


class HullEkf:
    """EKF state, covariance, time and thruster lag (see the module docstring)."""

    def __init__(self, cfg: EkfConfig | None = None):
        cfg = cfg or EkfConfig()
        cfg.validate()
        self.cfg = cfg
        bias = cfg.gnss_bias_mode in ("estimate", "consider")
        self.layout = StateLayout(cfg.disturbance_states, bias, cfg.water_current)
        self.hull = HULLS[cfg.hull]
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
        )
        self.thruster_params = ThrusterParams(
            max_thrust=cfg.thruster_max,
            reverse_ratio=cfg.thruster_reverse_ratio,
            time_constant=cfg.thruster_time_constant,
            deadband=cfg.thruster_deadband,
            misalignment=cfg.thruster_misalignment,
        )
        self.thrusters = Thrusters(self.thruster_params)
        mis = cfg.thruster_misalignment
        self._cm, self._sm = math.cos(mis), math.sin(mis)
        self._half_b = 0.5 * self.hull.thruster_sep
        self._xt = self.hull.thruster_x
        n = lay.n
        self.n = n
        self._I = np.eye(n)
        # measurement Jacobians of constant structure (never modified after this)
        self._H_pos = np.zeros((2, n))
        self._H_pos[0, X] = self._H_pos[1, Y] = 1.0
        if lay.b >= 0:
            self._H_pos[0, lay.b] = self._H_pos[1, lay.b + 1] = 1.0
        self._H_psi = np.zeros((1, n))
        self._H_psi[0, PSI] = 1.0
        self._H_rate = np.zeros((1, n))
        self._H_rate[0, 5] = 1.0
        self._R_imu: dict[tuple[float, float], np.ndarray] = {}
        self._diag = np.arange(n) * (n + 1)
        self._consider = cfg.gnss_bias_mode == "consider"
        self._bias_var = cfg.gnss_bias_sigma**2
        self.x = np.zeros(n)
        self.P = np.eye(n)
        self.t: float | None = None
        self.cmd = (0.0, 0.0)
        self.pd_repairs = 0
        self.pd_checks = 0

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

    def _tau(self, tp: float, ts: float) -> tuple[float, float, float]:
        """Eq 4 with ENU signs and the configured misalignment (``thrust_to_tau``)."""
        total = tp + ts
        tv = total * self._sm
        return (total * self._cm, tv, (ts - tp) * self._half_b * self._cm + self._xt * tv)

    def tau_now(self) -> tuple[float, float, float]:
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
        steps = max(1, math.ceil(dt / self.cfg.max_predict_dt - 1e-9))
        h = dt / steps
        x, P = self.x, self.P
        th = self.thrusters
        cp, cs = self.cmd
        step = self.model.step
        tau = self._tau
        for _ in range(steps):
            th.step(cp, cs, h)
            x, F, Q = step(x, tau(th.mean_port, th.mean_stbd), h)
            P = F @ P @ F.T + Q
        psi = x[PSI]
        if not -math.pi <= psi < math.pi:
            x[PSI] = wrap(psi)
        self.x = x
        self.P = (P + P.T) * 0.5  # F P F^T + Q is symmetric only to rounding: make it exact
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
        """
        nu = z - hx
        for i in angle_rows:
            nu[i] = wrap(nu[i])
        P = self.P
        PHt = P @ H.T
        S = H @ PHt + R
        Si, nis = _inv_nis(S, nu.tolist())
        if not (nis <= gate):  # also rejects NaN
            return UpdateResult(False, nis, nu, nu.shape[0])
        K = PHt @ Si
        if self._consider:
            b = self.layout.b
            K[b : b + 2, :] = 0.0
        x = self.x + K @ nu
        psi = x[PSI]
        if not -math.pi <= psi < math.pi:
            x[PSI] = wrap(psi)
        self.x = x
        G = 0.5 * (K @ S) - PHt
        N = K @ G.T
        P = P + (N + N.T)
        self.P = P
        self.pd_checks += 1
        if not _is_pd(P):
            self._repair()
        return UpdateResult(True, nis, nu, nu.shape[0])

    def _repair(self) -> None:
        """Clip P's eigenvalues to ``pd_min_eig`` (counted in ``pd_repairs``)."""
        w, Q = np.linalg.eigh(self.P)
        w = np.maximum(w, self.cfg.pd_min_eig)
        P = (Q * w) @ Q.T
        self.P = 0.5 * (P + P.T)
        self.pd_repairs += 1

    def check_pd(self) -> bool:
        """Check P now (symmetrise, Cholesky); repair it if needed. True if it was PD."""
        self.P = 0.5 * (self.P + self.P.T)
        self.pd_checks += 1
        if _is_pd(self.P):
            return True
        self._repair()
        return False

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
        cfg = self.cfg
        white_mode = self.layout.b < 0
        if cov is None:
            var = cfg.gnss_white_sigma**2 + (self._bias_var if white_mode else 0.0)
            return np.array([[var, 0.0], [0.0, var]])
        R = np.array(cov, dtype=float).reshape(2, 2)
        if white_mode:
            return R
        R = R.copy()
        f = cfg.gnss_min_white_fraction
        for i in range(2):
            R[i, i] = max(R[i, i] - self._bias_var, f * R[i, i])
        return R

    def h_gnss_position(self) -> tuple[np.ndarray, np.ndarray]:
        x = self.x
        b = self.layout.b
        if b >= 0:
            return np.array([x[X] + x[b], x[Y] + x[b + 1]]), self._H_pos
        return x[0:2].copy(), self._H_pos

    def update_gnss_position(self, e: float, n: float, cov=None) -> UpdateResult:
        """GNSS fix in map ENU (m); ``cov`` the receiver's 2x2 total covariance or None."""
        hx, H = self.h_gnss_position()
        return self.update(np.array([e, n]), hx, H, self.gnss_white_cov(cov), self.cfg.gate_gnss)

    def h_gnss_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        x = self.x
        psi, u, v = x[PSI], x[U], x[V]
        c, s = math.cos(psi), math.sin(psi)
        H = np.zeros((2, self.n))
        H[0, PSI], H[0, U], H[0, V] = -u * s - v * c, c, -s
        H[1, PSI], H[1, U], H[1, V] = u * c - v * s, s, c
        return np.array([u * c - v * s, u * s + v * c]), H

    def update_gnss_velocity(self, ve: float, vn: float, cov=None) -> UpdateResult:
        """GNSS velocity over ground, ENU m/s; ``cov`` 2x2 or None for the config."""
        if cov is None:
            var = self.cfg.gnss_vel_sigma**2
            cov = np.array([[var, 0.0], [0.0, var]])
        hx, H = self.h_gnss_velocity()
        R = np.asarray(cov, dtype=float).reshape(2, 2)
        return self.update(np.array([ve, vn]), hx, H, R, self.cfg.gate_gnss_vel)

    def update_heading(self, yaw: float, var: float | None = None) -> UpdateResult:
        """Compass yaw (rad, ENU, 0 = East, CCW+); innovation wrapped."""
        if var is None:
            var = self.cfg.compass_sigma**2
        return self.update(
            np.array([yaw]),
            self.x[PSI : PSI + 1].copy(),
            self._H_psi,
            np.array([[var]]),
            self.cfg.gate_compass,
            angle_rows=(0,),
        )

    def h_imu(self, with_accel: bool) -> tuple[np.ndarray, np.ndarray]:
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
        """IMU yaw rate (rad/s, FLU z) and, optionally, horizontal specific force (m/s^2)."""
        cfg = self.cfg
        if var_rate is None:
            var_rate = cfg.gyro_sigma**2
        with_accel = cfg.use_accelerometer and ax is not None and ay is not None
        hx, H = self.h_imu(with_accel)
        if with_accel:
            if var_accel is None:
                var_accel = cfg.accel_sigma**2
            z = np.array([yaw_rate, ax, ay])
            key = (var_rate, var_accel)
            R = self._R_imu.get(key)
            if R is None:  # sensors report the same variances message after message
                if len(self._R_imu) > 16:
                    self._R_imu.clear()
                R = self._R_imu[key] = np.diag([var_rate, var_accel, var_accel])
        else:
            z = np.array([yaw_rate])
            R = np.array([[var_rate]])
        gate = cfg.gate_imu if with_accel else cfg.gate_compass
        return self.update(z, hx, H, R, gate)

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
        self.x[PSI] = wrap(yaw)
        self._forget((PSI,), math.pi**2)

    def _forget(self, idx, var: float) -> None:
        P = self.P
        for i in idx:
            P[i, :] = 0.0
            P[:, i] = 0.0
            P[i, i] = var
