"""Identification of eq 5 (and eq 4's thruster errors) from recorded states and thrusts.

Design notes: ``docs/design/ident.md``, section ``morvarid_ident.fit``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
from morvarid_model.hull_sim import rk4_rates
from morvarid_model.params import MORVARID, HullParams
from morvarid_model.rates import ThrustLines, deriv_array, hull_coeffs, tau
from morvarid_model.thrusters import THRUSTERS_150N, ThrusterParams

from .data import Series, series_thrust

HULL_NAMES = ("m11", "m22", "m33", "du", "du2", "du3", "dv", "dv2", "dv3", "dr", "dr2", "dr3")
COUPLED_NAMES = ("dvr", "drv")
THRUST_NAMES = ("misalignment", "gain_diff")
CURRENT_NAMES = ("current_east", "current_north")
# what a parameter needs to be seen: the manoeuvre the report suggests
MANOEUVRE = {
    "m11": "speed steps (surge accelerations)",
    "du": "speed steps (steady runs at several speeds)",
    "du2": "speed steps (steady runs at several speeds)",
    "du3": "speed steps (steady runs at several speeds)",
    "m22": "a 20/20 zig-zag (sway accelerations)",
    "dv": "a 20/20 zig-zag (sway speed)",
    "dv2": "larger sway speeds than the thrusters make (else hold it: --fix)",
    "dv3": "larger sway speeds than the thrusters make (else hold it: --fix)",
    "m33": "a 20/20 zig-zag (yaw accelerations)",
    "dr": "a 20/20 zig-zag and turning circles both ways",
    "dr2": "turning circles both ways at two or more rates (else hold it: --fix)",
    "dr3": "turning circles both ways at two or more rates (else hold it: --fix)",
    "dvr": "a pivot turn (thrust opposite on the two sides: yaw with no Coriolis force "
    "m11 u r to hide Y_r) and turning circles at a second speed",
    "drv": "a pivot turn and turning circles at a second speed (sway-yaw coupling)",
    "misalignment": "straight runs on opposite headings",
    "gain_diff": "straight runs on opposite headings",
    "current_east": "straight runs on opposite headings",
    "current_north": "straight runs on opposite headings",
}
# state weights of the output error: 1 / (a typical error) of x, y, psi, u, v, r
SIGMA = np.array([0.5, 0.5, 0.02, 0.02, 0.02, 0.005])
# for the EKF's states: u and v there carry the EKF's own (default) hull model, so the
# fit leans on the position, heading and yaw rate (gyro) it has from the sensors
SIGMA_ODOMETRY = np.array([0.5, 0.5, 0.02, 1.0, 1.0, 0.005])
# weight of the zero prior on a segment's start offset (SIGMA units: sigma 10 SIGMA)
START_PRIOR = 0.1


@dataclass(frozen=True)
class Spec:
    """Which parameters are estimated (``model``, ``current``) around a base hull."""

    model: str = "diagonal"
    current: bool = False
    base: HullParams = MORVARID
    fixed: tuple[str, ...] = ()  # hull terms held at the base's values (not estimated)

    def __post_init__(self):
        bad = set(self.fixed) - set(HULL_NAMES + COUPLED_NAMES)
        if bad:
            raise ValueError(f"only hull terms can be fixed, not {sorted(bad)}")

    @property
    def names(self) -> tuple[str, ...]:
        n = HULL_NAMES + (COUPLED_NAMES if self.model == "coupled" else ()) + THRUST_NAMES
        n = tuple(x for x in n if x not in self.fixed)
        return n + (CURRENT_NAMES if self.current else ())

    def scale(self) -> np.ndarray:
        """Units of the fitted z = theta / scale (the base values; fixed sizes otherwise)."""
        fixed = {"dvr": 100.0, "drv": 1000.0, "misalignment": 0.01, "gain_diff": 0.01,
                 "current_east": 0.05, "current_north": 0.05}  # fmt: skip
        out = []
        for n in self.names:
            v = abs(getattr(self.base, n)) if n in HULL_NAMES + COUPLED_NAMES else 0.0
            out.append(v if v > 0 else fixed[n])
        return np.array(out)

    def start(self) -> np.ndarray:
        return np.array(
            [getattr(self.base, n) if hasattr(self.base, n) else 0.0 for n in self.names]
        )

    def lower(self) -> np.ndarray:
        lo = {n: 0.0 for n in HULL_NAMES}
        lo.update(m11=1e-3 * self.base.m11, m22=1e-3 * self.base.m22, m33=1e-3 * self.base.m33)
        return np.array([lo.get(n, -np.inf) for n in self.names])

    def hull(self, theta) -> HullParams:
        vals = {n: float(v) for n, v in zip(self.names, theta, strict=True)}
        hv = {n: vals[n] for n in HULL_NAMES + COUPLED_NAMES if n in vals}
        return replace(self.base, name="identified", model=self.model, **hv)


def _lanes(spec: Spec, theta: np.ndarray):
    """Hull coefficients, eq 4 lines, gains and current for a (L, p) stack of theta."""
    cols = {n: theta[:, i : i + 1] for i, n in enumerate(spec.names)}
    b = spec.base
    ns = SimpleNamespace(**{n: cols.get(n, getattr(b, n)) for n in HULL_NAMES + COUPLED_NAMES})
    if spec.model == "diagonal":
        ns.dvr = ns.drv = 0.0
    k = hull_coeffs(ns)
    mis = cols["misalignment"]
    lines = ThrustLines(0.5 * b.thruster_sep, np.cos(mis), np.sin(mis), b.thruster_x)
    gd = cols["gain_diff"]
    ce = cols.get("current_east", 0.0)
    cn = cols.get("current_north", 0.0)
    return k, lines, 1.0 + gd, 1.0 - gd, ce, cn


def simulate(spec: Spec, theta: np.ndarray, x0: np.ndarray, thrust: np.ndarray, dt: float):
    """Open-loop eq 2 + 4 + 5 for L parameter sets and S starts at once.

    ``theta`` (L, p), ``x0`` (S, 6) or per lane (L, S, 6), ``thrust`` (S, n, 2) the nominal actual thrust per
    step; returns (L, S, n + 1, 6) states (RK4 at ``dt``, ``hull_sim.rk4_rates``).
    """
    theta = np.atleast_2d(theta)
    k, lines, gp, gs, ce, cn = _lanes(spec, theta)
    L, (S, n, _) = theta.shape[0], thrust.shape
    s = [np.broadcast_to(x0[..., j], (L, S)).astype(float) for j in range(6)]
    out = np.empty((L, S, n + 1, 6))
    out[:, :, 0] = x0
    for j in range(n):
        fu, fv, fr = tau(gp * thrust[None, :, j, 0], gs * thrust[None, :, j, 1], lines)
        s = rk4_rates(s, fu, fv, fr, ce, cn, dt, k, deriv=deriv_array)
        out[:, :, j + 1] = np.stack(s, axis=-1)
    return out


@dataclass
class Segments:
    """Recorded stretches of ``n`` steps: their start states, thrust and states."""

    x0: np.ndarray  # (S, 6)
    thrust: np.ndarray  # (S, n, 2)
    states: np.ndarray  # (S, n + 1, 6)
    dt: float


def segments(series: list[Series], length: float, thrusters: ThrusterParams) -> Segments:
    """Cut each series into back-to-back segments of ``length`` s (the last part dropped)."""
    dt = series[0].dt
    if any(abs(s.dt - dt) > 1e-9 for s in series):
        raise ValueError("all bags must be read at the same rate")
    n = max(2, int(round(length / dt)))
    x0, th, st = [], [], []
    for s in series:
        tn = series_thrust(s, thrusters)
        for i0 in range(0, len(s.t) - n - 1, n):
            x0.append(s.states[i0])
            th.append(tn[i0 : i0 + n])
            st.append(s.states[i0 : i0 + n + 1])
    if len(x0) < 2:
        raise ValueError(f"the bags are too short for two {length} s segments")
    return Segments(np.array(x0), np.array(th), np.array(st), dt)


def equation_error(spec: Spec, series: list[Series], thrusters: ThrusterParams) -> np.ndarray:
    """The first guess: bounded linear least squares on eq 5's rows (no current)."""
    from scipy.optimize import lsq_linear
    from scipy.signal import savgol_filter

    b = spec.base
    names = [n for n in spec.names if n not in CURRENT_NAMES]
    blocks, rhs = [], []
    for s in series:
        dt = s.dt
        tn = series_thrust(s, thrusters)
        tn = 0.5 * (tn + np.vstack([tn[:1], tn[:-1]]))  # the thrust about each sample
        tp, ts = tn[:, 0], tn[:, 1]
        T = tp + ts
        _, _, _, u, v, r = s.states.T
        w = min(len(u) // 2 * 2 - 1, 11)
        ud, vd, rd = (savgol_filter(x, w, 2, deriv=1, delta=dt) for x in (u, v, r))
        z = np.zeros_like(u)
        cols = {
            "m11": (ud, u * r, -u * v), "m22": (-v * r, vd, u * v), "m33": (z, z, rd),
            "du": (u, z, z), "du2": (abs(u) * u, z, z), "du3": (u**3, z, z),
            "dv": (z, v, z), "dv2": (z, abs(v) * v, z), "dv3": (z, v**3, z),
            "dr": (z, z, r), "dr2": (z, z, abs(r) * r), "dr3": (z, z, r**3),
            "dvr": (z, r, z), "drv": (z, z, v),
            "misalignment": (z, -T, -b.thruster_x * T),
            "gain_diff": (-(tp - ts), z, 0.5 * b.thruster_sep * T),
        }  # fmt: skip
        rows = [np.column_stack([cols[n][a] for n in names]) for a in range(3)]
        rr = [T, z, (ts - tp) * 0.5 * b.thruster_sep]
        for n in spec.fixed:  # a held term is known: its force moves to the right side
            if n in HULL_NAMES or spec.model == "coupled":
                rr = [rr[a] - getattr(b, n) * cols[n][a] for a in range(3)]
        for a, m in enumerate((b.m11, b.m22, b.m33)):
            blocks.append(rows[a] / m)
            rhs.append(rr[a] / m)
    A, y = np.vstack(blocks), np.concatenate(rhs)
    idx = [spec.names.index(n) for n in names]
    sc, lo = spec.scale()[idx], spec.lower()[idx]
    sol = lsq_linear(A * sc, y, bounds=(lo / sc, np.full(len(idx), np.inf)))
    theta = spec.start()
    theta[idx] = sol.x * sc
    theta[spec.names.index("misalignment")] = math.asin(
        max(-0.5, min(0.5, theta[spec.names.index("misalignment")]))
    )
    return theta


@dataclass
class Result:
    """An identification: estimates, their uncertainty and what the data could not see."""

    spec: Spec
    names: tuple[str, ...]
    theta: np.ndarray
    se: np.ndarray
    corr: np.ndarray
    identified: np.ndarray  # bool per parameter
    data_se: np.ndarray  # the data's own standard error (no prior): the report's basis
    first_guess: np.ndarray
    singular_values: np.ndarray
    condition: float
    null_directions: list = field(default_factory=list)  # [(s/s_max, {name: weight})]
    rms: np.ndarray = field(default_factory=lambda: np.zeros(6))
    segments: int = 0
    nfev: int = 0

    @property
    def hull(self) -> HullParams:
        return self.spec.hull(self.theta)

    def value(self, name: str) -> float:
        return float(self.theta[self.names.index(name)])

    @property
    def misalignment(self) -> float:
        return self.value("misalignment")

    @property
    def gains(self) -> tuple[float, float]:
        g = self.value("gain_diff")
        return 1.0 + g, 1.0 - g

    @property
    def current(self) -> tuple[float, float]:
        if not self.spec.current:
            return 0.0, 0.0
        return self.value("current_east"), self.value("current_north")

    @property
    def unidentified(self) -> list[str]:
        return [n for n, ok in zip(self.names, self.identified, strict=True) if not ok]

    def suggestions(self) -> list[str]:
        """The manoeuvres that would pin down what this data could not (deduplicated)."""
        out: list[str] = []
        for n in self.unidentified:
            m = MANOEUVRE[n]
            if m not in out:
                out.append(m)
        return out


def _tolerance(names, theta, scale) -> np.ndarray:
    """What counts as pinned down: 2 % of a mass or damping (a cross damping: of its size),
    0.1 deg of misalignment, 0.005 of differential gain, 1 cm/s of current."""
    out = []
    for n, v, s in zip(names, theta, scale, strict=True):
        if n in HULL_NAMES:
            out.append(0.02 * max(abs(v), 0.05 * s))
        elif n in COUPLED_NAMES:
            out.append(0.02 * max(abs(v), s))
        else:
            out.append({"misalignment": math.radians(0.1), "gain_diff": 0.005}.get(n, 0.01))
    return np.array(out)


def _held_cov(spec: Spec, seg: Segments, theta, Jd, Hinv, sigma: float, w, sg) -> np.ndarray:
    """Covariance (z units) the held terms add to the estimated ones: each held at its
    base value with a relative sigma ``sigma``, through the fit's
    sensitivity dz/dz_held = -H^-1 J' J_held (the data Jacobian of the held columns)."""
    full = replace(spec, fixed=())
    th = full.start()
    for i, n in enumerate(spec.names):
        th[full.names.index(n)] = theta[i]
    sc_f = full.scale()
    idx = [full.names.index(n) for n in spec.fixed]
    z = th / sc_f
    h = 1e-5
    stack = np.vstack([z + h * np.eye(len(z))[idx], z - h * np.eye(len(z))[idx]])
    x0 = seg.x0 + (w.reshape(-1, 6) * sg if len(w) else 0.0)
    pred = simulate(full, stack * sc_f, x0, seg.thrust, seg.dt)[:, :, 1:, :]
    r = ((pred - seg.states[None, :, 1:, :]) / sg).reshape(len(stack), -1)
    Jh = (r[: len(idx)] - r[len(idx) :]).T / (2 * h)
    sig = sigma * np.abs(th[idx]) / sc_f[idx]
    S = -Hinv @ (Jd.T @ Jh)
    return (S * sig**2) @ S.T


def output_error(
    spec: Spec,
    series: list[Series],
    *,
    segment: float = 20.0,
    prior: float = 0.5,
    thrusters: ThrusterParams = THRUSTERS_150N,
    first_guess: np.ndarray | None = None,
    max_nfev: int = 60,
    held_sigma: float = 0.5,
    free_start: bool = False,
    sigma: np.ndarray | None = None,
) -> Result:
    """Fit the simulated segments to the recorded ones (see the module text); the
    ``spec.fixed`` terms held with a relative uncertainty ``held_sigma``; with
    ``free_start`` each segment's start state is estimated too (EKF states); ``sigma``
    the state weights (default ``SIGMA``; ``SIGMA_ODOMETRY`` for EKF states)."""
    from scipy.optimize import least_squares

    sg = SIGMA if sigma is None else np.asarray(sigma, dtype=float)

    seg = segments(series, segment, thrusters)
    theta0 = equation_error(spec, series, thrusters) if first_guess is None else first_guess
    sc, lo = spec.scale(), spec.lower()
    p = len(sc)
    z_prior = spec.start() / sc
    # the weak prior holds only the base hull's masses and damping (relative sigma ``prior``)
    w_prior = np.array([1.0 / prior if (prior > 0 and n in HULL_NAMES) else 0.0
                        for n in spec.names])  # fmt: skip
    meas = seg.states[:, 1:, :]
    h = 1e-5
    S = seg.x0.shape[0]
    q = 6 * S if free_start else 0  # the segments' start offsets, in sigma units
    w_start = np.full(q, START_PRIOR)
    eye6 = np.eye(6)

    def resid(zf):
        z, w = zf[:p], zf[p:].reshape(-1, 6)
        x0 = seg.x0 + (w * sg if q else 0.0)
        zs = [z, *(z + h * np.eye(p)), *(z - h * np.eye(p))]
        x0s = [x0] * len(zs)
        if q:  # one lane per start component moves it in every segment (each its own)
            zs += [z] * 12
            x0s += [x0 + sign * h * eye6[c] * sg for sign in (1, -1) for c in range(6)]
        pred = simulate(spec, np.array(zs) * sc, np.array(x0s), seg.thrust, seg.dt)
        r = (pred[:, :, 1:, :] - meas[None]) / sg
        return r.reshape(len(zs), -1)

    cache: dict = {}

    def lanes(zf):
        key = zf.tobytes()
        if key not in cache:
            cache.clear()
            r = resid(zf)
            jd = (r[1 : p + 1] - r[p + 1 : 2 * p + 1]).T / (2 * h)
            if q:
                dw = (r[2 * p + 1 : 2 * p + 7] - r[2 * p + 7 :]) / (2 * h)  # (6, N)
                jw = np.zeros((S, dw.shape[1] // S, S, 6))
                blocks = dw.reshape(6, S, -1).transpose(1, 2, 0)  # (S, rows, 6)
                jw[np.arange(S), :, np.arange(S), :] = blocks
                jd = np.hstack([jd, jw.reshape(dw.shape[1], q)])
            cache[key] = (r[0], jd)
        return cache[key]

    def fun(zf):
        return np.concatenate([lanes(zf)[0], w_prior * (zf[:p] - z_prior), w_start * zf[p:]])

    def jac(zf):
        jd = lanes(zf)[1]
        return np.vstack([jd, np.diag(np.concatenate([w_prior, w_start]))])

    z0 = np.concatenate([np.maximum(theta0 / sc, lo / sc + 1e-9), np.zeros(q)])
    lo_f = np.concatenate([lo / sc, np.full(q, -np.inf)])
    sol = least_squares(fun, z0, jac=jac, bounds=(lo_f, np.inf), x_scale=1.0,
                        max_nfev=max_nfev, method="trf")  # fmt: skip
    zf = sol.x
    z = zf[:p]
    rd, Jf = lanes(zf)
    Jd = Jf[:, :p]
    n_res = rd.size
    s2 = float(rd @ rd) / max(1, n_res - p - q)
    A = Jf.T @ Jf + np.diag(np.concatenate([np.zeros(p), w_start**2]))
    H = A + np.diag(np.concatenate([w_prior**2, np.zeros(q)]))
    Hi = np.linalg.pinv(H)
    # segment-clustered sandwich: residuals of one segment are one correlated block
    per = rd.reshape(S, -1)
    Jseg = Jf.reshape(S, -1, p + q)
    g = np.einsum("sn,snp->sp", per, Jseg)
    B = g.T @ g * (S / max(1, S - 1))
    cov = np.maximum(s2 * Hi, Hi @ B @ Hi)
    Ai = np.linalg.pinv(A, rcond=1e-12)
    cov_d = np.maximum(s2 * Ai, Ai @ B @ Ai)
    if spec.fixed and held_sigma > 0:  # the held terms' uncertainty, carried on
        cov = cov + _held_cov(spec, seg, z * sc, Jf, Hi, held_sigma, zf[p:], sg)
        cov_d = cov_d + _held_cov(spec, seg, z * sc, Jf, Ai, held_sigma, zf[p:], sg)
    cov, cov_d = cov[:p, :p], cov_d[:p, :p]  # the hull's (the starts marginalised)
    cov = 0.5 * (cov + cov.T)
    se_z = np.sqrt(np.maximum(np.diag(cov), 0.0))
    data_se = np.sqrt(np.maximum(np.diag(cov_d), 0.0)) * sc
    d = np.where(se_z > 0, se_z, 1.0)
    corr = cov / np.outer(d, d)
    theta = z * sc
    sv, vt = np.linalg.svd(Jd, full_matrices=False)[1:]
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    nulls = []
    for i, s in enumerate(sv):
        if s < 1e-3 * sv[0]:
            vec = vt[i]
            top = np.argsort(-np.abs(vec))[:3]
            nulls.append((float(s / sv[0]), {spec.names[j]: round(float(vec[j]), 3) for j in top}))
    identified = data_se <= _tolerance(spec.names, theta, sc)
    rms = np.sqrt(np.mean(((rd.reshape(S, -1, 6)) * sg) ** 2, axis=(0, 1)))
    return Result(spec, spec.names, theta, se_z * sc, corr, identified, data_se, theta0, sv,
                  cond, nulls, rms, S, int(sol.nfev))  # fmt: skip
