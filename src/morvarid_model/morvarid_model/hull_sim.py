"""The pure fixed-step hull simulator shared by sim_hull_node, the EKF and guidance tests.

Design notes: ``docs/design/model.md``, section ``morvarid_model.hull_sim``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .environment import CALM, Environment, EnvironmentParams
from .params import MORVARID, HullParams
from .rates import deriv, hull_coeffs, tau, thrust_lines
from .thrusters import THRUSTERS_150N, ThrusterParams, Thrusters

Controller = Callable[[float, np.ndarray], tuple[float, float]]


class Trajectory(NamedTuple):
    """Samples of a ``HullSimulator.run``: row k is the state after k steps."""

    t: np.ndarray  # (n+1,) s
    states: np.ndarray  # (n+1, 6) [x, y, psi, u, v, r]
    thrust: np.ndarray  # (n+1, 2) actual [T_port, T_stbd], N
    cmd: np.ndarray  # (n+1, 2) commands applied during the step that follows (last repeats)


class HullSimulator:
    """Fixed-step RK4 simulation of the 3-DOF hull with thrusters and environment."""

    def __init__(
        self,
        hull: HullParams = MORVARID,
        thrusters: ThrusterParams = THRUSTERS_150N,
        env: EnvironmentParams | Environment = CALM,
        dt: float = 0.01,
        x0=None,
        t0: float = 0.0,
    ):
        hull.validate()
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be > 0, got {dt}")
        self.hull = hull
        self.thruster_params = thrusters
        self.thrusters = Thrusters(thrusters)
        self.environment = env if isinstance(env, Environment) else Environment(env)
        self.dt = float(dt)
        self.steps = 0
        self._t0 = float(t0)
        self._k = hull_coeffs(hull)  # constants of the scalar eq 2 + 5 (``rates.deriv``)
        self._lines = thrust_lines(hull, thrusters.misalignment)  # eq 4 geometry
        self.reset(x0)

    # ------------------------------------------------------------------ state
    def reset(self, x0=None, t0: float | None = None) -> None:
        """Back to x0 (default all zero), time t0 (default the constructor's), thrust 0."""
        if t0 is not None:
            self._t0 = float(t0)
        if x0 is None:
            x0 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        s = [float(v) for v in np.asarray(x0, dtype=float).reshape(-1)]
        if len(s) != 6 or not all(math.isfinite(v) for v in s):
            raise ValueError(f"x0 must be 6 finite numbers [x, y, psi, u, v, r], got {x0}")
        self._s = s
        self.steps = 0
        self.thrusters.reset()
        cx, cy = self.environment.current_tuple(self.t)
        self._last = (0.0, 0.0, 0.0, cx, cy)

    @property
    def t(self) -> float:
        """Simulated time, s (t0 + steps * dt, no accumulated rounding)."""
        return self._t0 + self.steps * self.dt

    @property
    def state(self) -> np.ndarray:
        """[x, y, psi, u, v, r] (ENU m, rad continuous, body FLU m/s and rad/s); a copy."""
        return np.array(self._s)

    @state.setter
    def state(self, s) -> None:
        v = [float(x) for x in np.asarray(s, dtype=float).reshape(-1)]
        if len(v) != 6:
            raise ValueError("state must have 6 elements")
        self._s = v

    @property
    def thrust(self) -> tuple[float, float]:
        """Actual thrust (T_port, T_stbd) at the current time, N."""
        return self.thrusters.t_port, self.thrusters.t_stbd

    @property
    def mean_thrust(self) -> tuple[float, float]:
        """Mean actual thrust over the last step, N (what the battery model drains by)."""
        return self.thrusters.mean_port, self.thrusters.mean_stbd

    def current(self) -> np.ndarray:
        """Water current (ENU, m/s) at the current time."""
        return self.environment.current(self.t)

    def tau(self) -> np.ndarray:
        """Eq 4 force [tau_u, tau_v, tau_r] of the current actual thrust."""
        return np.array(tau(*self.thrust, self._lines))

    # ------------------------------------------------------------------ step
    def step(self, cmd_port: float, cmd_stbd: float) -> None:
        """Advance exactly one ``dt`` with the thrust commands (N) held over the step."""
        dt = self.dt
        t = self._t0 + self.steps * dt
        th = self.thrusters
        th.step(cmd_port, cmd_stbd, dt)
        fu, fv, fr = tau(th.mean_port, th.mean_stbd, self._lines)
        env = self.environment
        if not env.calm:
            wu, wv, wr = env.tau_w_tuple(t)
            fu += wu
            fv += wv
            fr += wr
        cx, cy = env.current_tuple(t)
        self._last = (fu, fv, fr, cx, cy)
        self._s = rk4_rates(self._s, fu, fv, fr, cx, cy, dt, self._k)
        self.steps += 1

    def derivative(self) -> np.ndarray:
        """s' = f(s) at the present state with the last step's forces and current.

        (x', y' over ground in ENU; u', v', r' the body-frame accelerations of eq 5), for
        the simulated IMU's accelerometers.
        """
        x, y, psi, u, v, r = self._s
        fu, fv, fr, cx, cy = self._last
        a, b, c, d, e = deriv(psi, u, v, r, fu, fv, fr, cx, cy, self._k)
        return np.array([a, b, r, c, d, e])

    def run(
        self,
        duration: float,
        controller: Controller | tuple[float, float] = (0.0, 0.0),
        record_every: int = 1,
    ) -> Trajectory:
        """Step for ``duration`` s (rounded to whole steps).

        ``controller(t, state) -> (cmd_port, cmd_stbd)`` is called before every step
        (state as a numpy copy), or pass a constant (cmd_port, cmd_stbd) tuple. Returns
        the recorded samples (every ``record_every`` steps, plus the start).
        """
        n = int(round(duration / self.dt))
        const = None if callable(controller) else (float(controller[0]), float(controller[1]))
        ts, ss, th, cm = [self.t], [list(self._s)], [self.thrust], []
        for k in range(n):
            if const is None:
                cp, cs = controller(self.t, self.state)
            else:
                cp, cs = const
            if k % record_every == 0:
                cm.append((cp, cs))
            self.step(cp, cs)
            if (k + 1) % record_every == 0:
                ts.append(self.t)
                ss.append(list(self._s))
                th.append(self.thrust)
        while len(cm) < len(ts):
            cm.append(cm[-1] if cm else (0.0, 0.0))
        return Trajectory(np.array(ts), np.array(ss), np.array(th), np.array(cm[: len(ts)]))


def rk4_rates(s, fu, fv, fr, cx, cy, dt, k, deriv=deriv):
    """One RK4 step of eq 2 + 5; ``deriv=rates.deriv_array`` steps numpy arrays of states."""
    x, y, psi, u, v, r = s
    h = 0.5 * dt
    a1, b1, c1, d1, e1 = deriv(psi, u, v, r, fu, fv, fr, cx, cy, k)
    a2, b2, c2, d2, e2 = deriv(
        psi + h * r, u + h * c1, v + h * d1, r + h * e1, fu, fv, fr, cx, cy, k
    )
    r2 = r + h * e1
    a3, b3, c3, d3, e3 = deriv(
        psi + h * r2, u + h * c2, v + h * d2, r + h * e2, fu, fv, fr, cx, cy, k
    )
    r3 = r + h * e2
    r4 = r + dt * e3
    a4, b4, c4, d4, e4 = deriv(psi + dt * r3, u + dt * c3, v + dt * d3, r4, fu, fv, fr, cx, cy, k)
    w = dt / 6.0
    return [
        x + w * (a1 + 2.0 * (a2 + a3) + a4),
        y + w * (b1 + 2.0 * (b2 + b3) + b4),
        psi + w * (r + 2.0 * (r2 + r3) + r4),
        u + w * (c1 + 2.0 * (c2 + c3) + c4),
        v + w * (d1 + 2.0 * (d2 + d3) + d4),
        r + w * (e1 + 2.0 * (e2 + e3) + e4),
    ]
