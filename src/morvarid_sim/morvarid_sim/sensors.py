"""Sensor error models of the simulated devices (pure numpy, seeded).

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.sensors``.
"""

from __future__ import annotations

import math

import numpy as np

G = 9.80665


class GaussMarkov:
    """First-order Gauss-Markov process, stationary from the start."""

    def __init__(self, sigma: float, tau: float, rng: np.random.Generator, n: int = 2):
        self.sigma, self.tau = float(sigma), float(tau)
        self.value = sigma * rng.standard_normal(n)

    def step(self, dt: float, noise: np.ndarray) -> np.ndarray:
        a = math.exp(-dt / self.tau)
        self.value = a * self.value + self.sigma * math.sqrt(1.0 - a * a) * noise
        return self.value


def imu_truth(state, deriv, mag_h: float, mag_down: float, variation_deg: float):
    """Noise-free VN-100 channels from the hull state and its derivative.

    ``state`` = [x, y, psi, u, v, r] (ENU/FLU), ``deriv`` its time derivative (velocity
    over ground). Returns (yaw_ned_deg, pitch_deg, roll_deg, mag_frd, accel_frd,
    gyro_frd): the inertial acceleration in body axes is a = nu' + r x nu
    (a_x = u' - r v, a_y = v' + r u); the specific force adds +g along z up (FLU), so in
    FRD z is -g when level. The field is [H cos(dec), H sin(dec), Z] in NED rotated by
    the yaw (the model has no roll or pitch).
    """
    _, _, psi, u, v, r = state
    du, dv = deriv[3], deriv[4]
    ax, ay = du - r * v, dv + r * u
    yaw_ned = (90.0 - math.degrees(psi)) % 360.0
    yn = math.radians(yaw_ned)
    dec = math.radians(variation_deg)
    mn, me = mag_h * math.cos(dec), mag_h * math.sin(dec)
    c, s = math.cos(yn), math.sin(yn)
    mag = (c * mn + s * me, -s * mn + c * me, mag_down)
    accel = (ax, -ay, -G)
    gyro = (0.0, 0.0, -r)
    return yaw_ned, 0.0, 0.0, mag, accel, gyro


class GnssError:
    """Position (white + Gauss-Markov bias), height and velocity errors."""

    def __init__(self, noise, bias_sigma, bias_tau, alt_noise, vel_noise, rng):
        self.rng = rng
        self.noise, self.alt_noise, self.vel_noise = noise, alt_noise, vel_noise
        self.bias = GaussMarkov(bias_sigma, bias_tau, rng)

    @property
    def sigma_axis(self) -> float:
        """1-sigma per horizontal axis of the whole model (what GST reports)."""
        return math.hypot(self.noise, self.bias.sigma)

    def sample(self, dt: float) -> tuple[float, float, float, float, float]:
        """(dE, dN, dU, dVe, dVn) for an epoch ``dt`` after the previous one."""
        w = self.rng.standard_normal(7)
        b = self.bias.step(dt, w[0:2])
        return (
            float(b[0] + self.noise * w[2]),
            float(b[1] + self.noise * w[3]),
            float(self.alt_noise * w[4]),
            float(self.vel_noise * w[5]),
            float(self.vel_noise * w[6]),
        )


def sonar_position(x: float, y: float, psi: float, offset) -> tuple[float, float]:
    """ENU position of a body-frame (FLU) mounting offset [x fwd, y left]."""
    c, s = math.cos(psi), math.sin(psi)
    return x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1]
