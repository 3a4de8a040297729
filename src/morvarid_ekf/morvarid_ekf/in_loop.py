"""The real estimator inside a pure closed loop (SIMULATED sensors, no rclpy).

Design notes: ``docs/design/ekf.md``, section ``morvarid_ekf.in_loop``.
"""

from __future__ import annotations

import math

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_model.dynamics import f as hull_f

from .config import EkfConfig
from .estimator import Estimator, ThrustCommand
from .synthetic import SensorErrorModel, SimulatedSensors


class LoopEstimator:
    """Simulated sensors of a ``HullSimulator`` fed to the real ``Estimator``."""

    def __init__(
        self,
        cfg: EkfConfig | None = None,
        sensors: SensorErrorModel | None = None,
        seed: int = 0,
        compass_bias: float = 0.0,
        gnss_outage: tuple[float, float] | None = None,
    ):
        sensors = sensors or SensorErrorModel()
        self.gnss_outage = gnss_outage  # (start, end) s: no GNSS fix or velocity in it
        self.cfg = cfg or EkfConfig()
        self.est = Estimator(self.cfg)
        self.sensors = SimulatedSensors(sensors, seed)
        self.model = sensors
        self.compass_bias = float(compass_bias)  # rad, ENU (CCW +)
        self._next = {"imu": 0.0, "compass": 0.0, "gnss": 0.0}
        self._period = {
            "imu": 1.0 / sensors.imu_rate,
            "compass": 1.0 / sensors.compass_rate,
            "gnss": 1.0 / sensors.gnss_rate,
        }
        self.fix_t: list[float] = []
        self.fix_err: list[tuple[float, float]] = []  # raw fix minus truth, ENU m

    def observe(self, sim) -> None:
        """Sample (and feed) every sensor due at the simulator's current time."""
        t = sim.t
        s = sim.state
        sens, est, eps = self.sensors, self.est, 1e-9
        if t + eps >= self._next["imu"]:
            self._next["imu"] += self._period["imu"]
            env = sim.environment
            d = hull_f(s, sim.tau(), sim.hull, env.current(t), env.tau_w(t))
            accel = (d[3] - s[5] * s[4], d[4] + s[5] * s[3])
            est.process(sens.imu(t, s, accel))
        if t + eps >= self._next["compass"]:
            self._next["compass"] += self._period["compass"]
            h = sens.heading(t, s)
            if self.compass_bias:
                h = h._replace(yaw=float(wrap_pi(h.yaw + self.compass_bias)))
            est.process(h)
        if t + eps >= self._next["gnss"]:
            self._next["gnss"] += self._period["gnss"]
            out = self.gnss_outage
            if out is not None and out[0] <= t < out[1]:
                return
            fix = sens.gnss_fix(t, s)
            est.process(fix)
            self.fix_t.append(t)
            self.fix_err.append((fix.e - s[0], fix.n - s[1]))
            est.process(sens.gnss_velocity(t, s))

    def command(self, t: float, port: float, stbd: float) -> None:
        """The thrust commands the mixer sent at ``t`` (N)."""
        self.est.process(ThrustCommand(t, port, stbd))

    def state(self, t: float) -> np.ndarray | None:
        """[x, y, psi, u, v, r] estimated at ``t``, or None before initialisation."""
        if not self.est.initialized:
            return None
        x, _, _ = self.est.state_at(t)
        out = x[:6].copy()
        out[2] = float(wrap_pi(out[2]))
        return out

    def water_current(self, t: float) -> tuple[float, float, float] | None:
        """(east, north, largest sigma per axis) of the water current estimated at ``t``
        (what ``ekf_node`` publishes on ``ekf/water_current``), None without the states."""
        c = self.est.layout.c
        if not self.est.initialized or c < 0:
            return None
        x, P, _ = self.est.state_at(t)
        sigma = math.sqrt(max(P[c, c], P[c + 1, c + 1], 0.0))
        return float(x[c]), float(x[c + 1]), sigma

    def full_state(self) -> np.ndarray:
        return self.est.x.copy()

    @property
    def raw_fix_rms(self) -> float:
        """RMS of the raw fixes' horizontal error (m): the receiver alone."""
        e = np.asarray(self.fix_err)
        return float(math.sqrt(np.mean(np.sum(e * e, axis=1)))) if len(e) else math.nan
