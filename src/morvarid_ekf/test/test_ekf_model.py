"""The EKF's discrete process model: against the hull model, and its Jacobians against
central finite differences of the discrete map it actually propagates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_ekf.filter import HullEkf
from morvarid_ekf.model import ProcessModel, StateLayout
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import HULLS, MORVARID, MUSKE_2008
from morvarid_model.rates import hull_coeffs, rates

from morvarid_ekf.config import EkfConfig
from morvarid_model import dynamics

LAYOUTS = [
    StateLayout(False, False, False),
    StateLayout(True, True, False),
    StateLayout(True, True, True),
    StateLayout(False, False, True),
    StateLayout(True, True, True, True),
    StateLayout(False, False, False, True),
]


def _random_state(rng, lay: StateLayout) -> np.ndarray:
    x = np.zeros(lay.n)
    x[:6] = [
        rng.uniform(-50, 50),
        rng.uniform(-50, 50),
        rng.uniform(-math.pi, math.pi),
        rng.uniform(-0.5, 2.0),
        rng.uniform(-0.3, 0.3),
        rng.uniform(-0.2, 0.2),
    ]
    if lay.d >= 0:
        x[lay.d : lay.d + 3] = rng.normal(0, [0.01, 0.005, 0.003])
    if lay.b >= 0:
        x[lay.b : lay.b + 2] = rng.normal(0, 0.2, 2)
    if lay.c >= 0:
        x[lay.c : lay.c + 2] = rng.normal(0, 0.3, 2)
    if lay.k >= 0:
        x[lay.k : lay.k + 3] = rng.normal(0, 0.05, 3)
    return x


def _tau(rng, lay: StateLayout) -> np.ndarray:
    """A random (tau_u, tau_v, tau_r), with the total thrust the thrust-line bias
    states act on as a fourth element when the layout has them."""
    tau = rng.uniform(-150, 150, 3)
    return np.append(tau, rng.uniform(-100, 300)) if lay.k >= 0 else tau


@pytest.mark.parametrize("hull", [MORVARID, MUSKE_2008], ids=lambda h: h.name)
def test_ekf_rates_match_the_hull_model(hull):
    rng = np.random.default_rng(1)
    k = hull_coeffs(hull)
    for _ in range(50):
        s = _random_state(rng, StateLayout(False, False, False))
        tau = rng.uniform(-100, 100, 3)
        cur = rng.normal(0, 0.3, 2)
        xd, yd, ud, vd, rd, Ju, Jv, Jr = rates(*s[2:6], *tau, *cur, k)
        f = dynamics.f(s, tau, hull, cur)
        np.testing.assert_allclose([xd, yd, s[5], ud, vd, rd], f, rtol=1e-12, atol=1e-12)
        J = dynamics.jacobian(s, tau, hull, cur)
        for row, ours in ((3, Ju), (4, Jv), (5, Jr)):
            np.testing.assert_allclose(ours[:4], J[row, 2:6], rtol=1e-10, atol=1e-12)


def test_ekf_current_partials_against_finite_differences():
    rng = np.random.default_rng(2)
    k = hull_coeffs(MORVARID)
    for _ in range(30):
        s = _random_state(rng, StateLayout(False, False, False))
        tau = rng.uniform(-100, 100, 3)
        cur = rng.normal(0, 0.3, 2)
        _, _, _, _, _, Ju, Jv, Jr = rates(*s[2:6], *tau, *cur, k)
        for j in range(2):
            e = 1e-6
            cp, cm = cur.copy(), cur.copy()
            cp[j] += e
            cm[j] -= e
            fd = (dynamics.f(s, tau, MORVARID, cp) - dynamics.f(s, tau, MORVARID, cm)) / (2 * e)
            np.testing.assert_allclose([Ju[4 + j], Jv[4 + j], Jr[4 + j]], fd[3:6], atol=1e-7)


@pytest.mark.parametrize("hull", ["morvarid", "morvarid_coupled"])
@pytest.mark.parametrize("lay", LAYOUTS, ids=lambda lay: ",".join(lay.names[6:]) or "base")
def test_ekf_transition_matrix_is_the_jacobian_of_the_discrete_step(lay, hull):
    model = ProcessModel(HULLS[hull], lay)
    rng = np.random.default_rng(3)
    for h in (0.02, 0.05):
        for _ in range(20):
            x = _random_state(rng, lay)
            tau = _tau(rng, lay)
            _, F, _ = model.step(x, tau, h)
            fd = np.zeros_like(F)
            for j in range(lay.n):
                e = 1e-6 * max(1.0, abs(x[j]))
                xp, xm = x.copy(), x.copy()
                xp[j] += e
                xm[j] -= e
                fd[:, j] = (model.step(xp, tau, h)[0] - model.step(xm, tau, h)[0]) / (2 * e)
            np.testing.assert_allclose(F, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(
    "lay", LAYOUTS[1:3] + LAYOUTS[4:], ids=["bias", "current", "thrust_bias", "thrust_only"]
)
def test_ekf_imu_jacobian_against_finite_differences(lay):
    model = ProcessModel(MORVARID, lay)
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = _random_state(rng, lay)
        tau = _tau(rng, lay)
        ax, ay, H = model.body_accel(x, tau)
        for j in range(lay.n):
            e = 1e-6 * max(1.0, abs(x[j]))
            xp, xm = x.copy(), x.copy()
            xp[j] += e
            xm[j] -= e
            p, m = model.body_accel(xp, tau), model.body_accel(xm, tau)
            fd = [(xp[5] - xm[5]) / (2 * e), (p[0] - m[0]) / (2 * e), (p[1] - m[1]) / (2 * e)]
            np.testing.assert_allclose(H[:, j], fd, rtol=1e-6, atol=1e-8)
        # the accelerometer model is the hull's acceleration seen in the rotating frame
        s = x[:6]
        cur = x[lay.c : lay.c + 2] if lay.c >= 0 else (0.0, 0.0)
        tau_h = tau[:3].copy()
        if lay.k >= 0:  # the bias states' force: T [k_u, k_v, k_r + x_t k_v]
            ku, kv, kr = x[lay.k : lay.k + 3]
            tau_h += tau[3] * np.array([ku, kv, kr + MORVARID.thruster_x * kv])
        f = dynamics.f(s, tau_h, MORVARID, cur)
        d = x[lay.d : lay.d + 2] if lay.d >= 0 else (0.0, 0.0)
        assert ax == pytest.approx(f[3] + d[0] - s[5] * s[4], abs=1e-12)
        assert ay == pytest.approx(f[4] + d[1] + s[5] * s[3], abs=1e-12)


def test_ekf_velocity_jacobian_against_finite_differences():
    ekf = HullEkf(EkfConfig(water_current=True))
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = _random_state(rng, ekf.layout)
        ekf.x = x.copy()
        _, H = ekf.h_gnss_velocity()
        for j in range(ekf.n):
            e = 1e-6
            ekf.x = x.copy()
            ekf.x[j] += e
            hp = ekf.h_gnss_velocity()[0]
            ekf.x = x.copy()
            ekf.x[j] -= e
            hm = ekf.h_gnss_velocity()[0]
            np.testing.assert_allclose(H[:, j], (hp - hm) / (2 * e), atol=1e-8)


def test_ekf_gauss_markov_noise_keeps_the_stationary_variance():
    """Q of the GM states is exact: with no updates their variance stays sigma^2."""
    cfg = EkfConfig()
    ekf = HullEkf(cfg)
    x, P = ekf.default_prior()
    ekf.initialize(0.0, x, P)
    ekf.predict(600.0)
    b, d = ekf.layout.b, ekf.layout.d
    assert ekf.P[b, b] == pytest.approx(cfg.gnss_bias_sigma**2, rel=1e-9)
    for i in range(3):
        assert ekf.P[d + i, d + i] == pytest.approx(cfg.disturbance_sigma[i] ** 2, rel=1e-9)


def test_ekf_euler_discretisation_error_is_centimetres_over_30_s():
    """The filter's Euler model at 50 Hz against the simulator's RK4 at 100 Hz.

    30 s of a hard turn (0.18 rad/s) with no measurement: under 5 cm of position and
    half a degree of heading (picked up while the yaw rate spins up), against the
    metres a 30 s GNSS outage is allowed.
    """
    sim = HullSimulator(x0=[0, 0, 0, 1.1, 0, 0])
    ekf = HullEkf(
        EkfConfig(
            disturbance_states=False,
            gnss_bias_mode="white",
            water_current=False,
            thrust_bias=False,
        )
    )
    assert ekf.n == 6
    ekf.initialize(0.0, np.array([0, 0, 0, 1.1, 0, 0.0]), np.eye(6))
    cmd = (40.0, 80.0)  # a steady turn: where Euler's error shows most
    ekf.set_command(*cmd)
    for k in range(1, 1501):
        sim.step(*cmd)
        sim.step(*cmd)
        ekf.predict(0.02 * k)
    s = sim.state
    assert math.hypot(ekf.x[0] - s[0], ekf.x[1] - s[1]) < 0.05
    assert abs(math.remainder(ekf.x[2] - s[2], 2 * math.pi)) < math.radians(0.5)
