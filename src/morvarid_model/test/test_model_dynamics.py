"""Hull dynamics (eq 2, 4, 5), Jacobian, RK4 and the pure hull simulator."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator, rk4_rates
from morvarid_model.params import (
    HULLS,
    KJERSTAD_2009,
    MORVARID,
    MUSKE_2008,
    added_mass_eq6,
    with_design_damping,
)
from morvarid_model.thrusters import ThrusterParams

from morvarid_model import dynamics

NO_LAG = ThrusterParams(time_constant=0.0)


def _surge_root(p, thrust_total):
    """Positive real root of du u + du2 u|u| + du3 u^3 = T (u > 0)."""
    roots = np.roots([p.du3, p.du2, p.du, -thrust_total])
    real = [r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0]
    assert len(real) == 1
    return real[0]


def test_steady_surge_2x60N_matches_damping_root():
    u_star = _surge_root(MORVARID, 120.0)
    assert 1.17 < u_star < 1.20  # about 1.185 m/s
    sim = HullSimulator(dt=0.01)
    sim.run(200.0, (60.0, 60.0))
    s = sim.state
    assert s[3] == pytest.approx(u_star, rel=0.01)
    assert abs(s[4]) < 1e-9 and abs(s[5]) < 1e-9 and abs(s[2]) < 1e-12
    # it travelled East (psi = 0) and not North
    assert s[0] > 100.0 and abs(s[1]) < 1e-9


@pytest.mark.parametrize("hull", [MUSKE_2008, KJERSTAD_2009])
def test_steady_surge_other_table2_hulls(hull):
    thrust = 2.0 * hull.du  # a force that gives about 1 m/s on the linear term alone
    u_star = _surge_root(hull, thrust)
    s = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = np.array([thrust, 0.0, 0.0])
    for _ in range(int(20 * hull.m11 / hull.du / 0.01)):
        s = dynamics.rk4_step(s, tau, 0.01, hull)
    assert s[3] == pytest.approx(u_star, rel=0.01)


def test_turn_direction_more_starboard_thrust_turns_ccw():
    sim = HullSimulator(x0=[0, 0, 0, 1.0, 0, 0])
    traj = sim.run(5.0, (40.0, 80.0))
    r = traj.states[:, 5]
    psi = traj.states[:, 2]
    assert np.all(r[1:] > 0)
    assert np.all(np.diff(psi) > 0)
    # turning to port from East: the boat moves North (y grows)
    assert traj.states[-1, 1] > 0
    # and the mirror command turns clockwise
    sim2 = HullSimulator(x0=[0, 0, 0, 1.0, 0, 0])
    traj2 = sim2.run(5.0, (80.0, 40.0))
    np.testing.assert_allclose(traj2.states[:, 5], -r, atol=1e-12)
    tau = dynamics.thrust_to_tau(40.0, 80.0, MORVARID)
    assert tau[2] == pytest.approx(40.0 * 0.6)
    assert tau[0] == pytest.approx(120.0) and tau[1] == 0.0


def test_tau_to_thrust_inverts_thrust_to_tau():
    tp, ts = dynamics.tau_to_thrust(100.0, -15.0, MORVARID)
    tau = dynamics.thrust_to_tau(tp, ts, MORVARID)
    assert tau[0] == pytest.approx(100.0) and tau[2] == pytest.approx(-15.0)


def test_no_thrust_speed_decays_monotonically():
    sim = HullSimulator(x0=[0, 0, 0.3, 2.0, 0.3, 0.2])
    traj = sim.run(60.0, (0.0, 0.0))
    nu = traj.states[:, 3:]
    speed = np.hypot(nu[:, 0], nu[:, 1])
    assert np.all(np.diff(speed) < 0)
    # the Coriolis terms do no work: kinetic energy falls strictly (yaw rate alone need not)
    p = MORVARID
    energy = 0.5 * (p.m11 * nu[:, 0] ** 2 + p.m22 * nu[:, 1] ** 2 + p.m33 * nu[:, 2] ** 2)
    assert np.all(np.diff(energy) < 0)
    assert speed[-1] < 0.1 * speed[0]


def _integrate(s0, tau, dt, t_end, p=MORVARID, current=(0.0, 0.0)):
    s = np.array(s0, dtype=float)
    for _ in range(int(round(t_end / dt))):
        s = dynamics.rk4_step(s, tau, dt, p, current)
    return s


def test_rk4_global_error_falls_16x_when_step_halves():
    s0 = [0.0, 0.0, 0.2, 0.5, 0.1, 0.0]
    tau = np.array([150.0, 0.0, 60.0])  # strong turn: nonlinear Coriolis and damping
    cur = (0.3, -0.2)
    t_end = 10.0
    ref = _integrate(s0, tau, 0.005, t_end, current=cur)
    e1 = np.max(np.abs(_integrate(s0, tau, 0.4, t_end, current=cur) - ref))
    e2 = np.max(np.abs(_integrate(s0, tau, 0.2, t_end, current=cur) - ref))
    e3 = np.max(np.abs(_integrate(s0, tau, 0.1, t_end, current=cur) - ref))
    assert 12.0 < e1 / e2 < 20.0, (e1, e2)
    assert 12.0 < e2 / e3 < 20.0, (e2, e3)


def test_hull_sim_rk4_converges_at_fourth_order():
    def final(dt):
        sim = HullSimulator(thrusters=NO_LAG, dt=dt, x0=[0, 0, 0.2, 0.5, 0.1, 0.0])
        sim.run(10.0, (20.0, 140.0))
        return sim.state

    ref = final(0.005)
    e1 = np.max(np.abs(final(0.4) - ref))
    e2 = np.max(np.abs(final(0.2) - ref))
    assert 12.0 < e1 / e2 < 20.0, (e1, e2)


def test_scalar_rk4_matches_dynamics_rk4_step():
    rng = np.random.default_rng(3)
    sim = HullSimulator()
    for _ in range(50):
        s = rng.normal(size=6) * [10, 10, 3, 1.5, 0.5, 0.3]
        tau = rng.normal(size=3) * [100, 10, 50]
        cur = tuple(rng.normal(size=2) * 0.5)
        ref = dynamics.rk4_step(s, tau, 0.05, MORVARID, cur)
        got = rk4_rates(list(s), *tau, *cur, 0.05, sim._k)
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-12)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(7)
    for p in (MORVARID, MUSKE_2008):
        for _ in range(20):
            s = rng.normal(size=6) * [10, 10, 3, 1.5, 0.5, 0.3]
            tau = rng.normal(size=3) * [100, 10, 50]
            cur = tuple(rng.normal(size=2) * 0.5)
            J = dynamics.jacobian(s, tau, p, cur)
            Jn = np.zeros((6, 6))
            h = 1e-6
            for i in range(6):
                e = np.zeros(6)
                e[i] = h
                Jn[:, i] = (dynamics.f(s + e, tau, p, cur) - dynamics.f(s - e, tau, p, cur)) / (
                    2 * h
                )
            np.testing.assert_allclose(J, Jn, rtol=1e-5, atol=1e-6 * (1 + np.abs(Jn).max()))


def test_current_drifts_thrust_free_boat_at_current_velocity():
    cur = EnvironmentParams(current_east=0.2, current_north=-0.15)
    sim = HullSimulator(env=cur, x0=[0, 0, 0.7, 0, 0, 0])
    sim.run(300.0, (0.0, 0.0))
    x, y, psi, u, v, _ = sim.state
    ve = u * math.cos(psi) - v * math.sin(psi)
    vn = u * math.sin(psi) + v * math.cos(psi)
    assert ve == pytest.approx(0.2, abs=1e-3)
    assert vn == pytest.approx(-0.15, abs=1e-3)
    # a boat already moving with the water keeps doing so exactly (no relative flow)
    c, s = math.cos(0.7), math.sin(0.7)
    nu_c = (c * 0.2 + s * -0.15, -s * 0.2 + c * -0.15)
    sim2 = HullSimulator(env=cur, x0=[0, 0, 0.7, nu_c[0], nu_c[1], 0])
    sim2.run(100.0, (0.0, 0.0))
    np.testing.assert_allclose(sim2.state[:2], [20.0, -15.0], atol=1e-9)


def test_current_shifts_ground_track_of_a_thrusting_boat():
    # a cross current carries a boat heading East to the North at the current speed; it
    # starts moving with the water (no relative sway, which the Munk moment would amplify)
    sim = HullSimulator(env=EnvironmentParams(current_north=0.1), x0=[0, 0, 0, 0, 0.1, 0])
    sim.run(200.0, (60.0, 60.0))
    x, y, psi, u, v, r = sim.state
    assert abs(psi) < 1e-9
    assert v == pytest.approx(0.1, abs=1e-3)  # steady: relative sway zero
    assert y == pytest.approx(0.1 * 200.0, rel=0.05)


def test_same_seed_same_trajectory_and_different_seed_differs():
    def run(seed):
        env = EnvironmentParams(
            current_east=0.1,
            current_var_amplitude=0.05,
            gust_force=15.0,
            gust_moment=5.0,
            wave_force=10.0,
            wave_moment=3.0,
            seed=seed,
        )
        sim = HullSimulator(env=env)
        return sim.run(30.0, lambda t, s: (60.0 + 10 * math.sin(t), 60.0)).states

    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3


def test_misalignment_and_gain_error_make_equal_commands_turn():
    for thr in (ThrusterParams(misalignment=math.radians(2.0)), ThrusterParams(gain_stbd=0.95)):
        sim = HullSimulator(thrusters=thr)
        sim.run(60.0, (60.0, 60.0))
        assert abs(sim.state[1]) > 1.0, thr  # drifted off the East line
    # misalignment + CCW gives a side force to port and a moment about the CG
    tau = dynamics.thrust_to_tau(60.0, 60.0, MORVARID, misalignment=math.radians(2.0))
    assert tau[1] > 0 and tau[2] == pytest.approx(MORVARID.thruster_x * tau[1])


def test_time_is_exact_multiple_of_dt_and_reset():
    sim = HullSimulator(dt=0.01)
    for _ in range(1000):
        sim.step(10.0, 10.0)
    assert sim.t == 10.0
    assert sim.thrust[0] > 0
    sim.reset()
    assert sim.t == 0.0 and np.all(sim.state == 0) and sim.thrust == (0.0, 0.0)
    with pytest.raises(ValueError):
        HullSimulator(x0=[0, 0, 0])
    with pytest.raises(ValueError):
        HullSimulator(dt=0.0)


def test_eq6_added_mass_and_table2_discrepancy():
    """Eq 6 gives m11 = 735 kg like Table 2 but m22 about 3791 kg, not 1453 kg.

    With m 700 kg, L 3 m, D 0.8 m and sea water (rho 1025): the sway added mass
    0.5 rho pi D^2 L = 3091 kg alone is twice Table 2's whole m22 (3716 kg at rho 1000). Table 2's 1453 kg is what the paper
    simulated with, so MORVARID keeps it; this test pins the documented gap.
    """
    m11, m22, m33 = added_mass_eq6(700.0, 3.0, 0.8, 0.4, 0.8)
    assert m11 == pytest.approx(MORVARID.m11)
    assert m22 == pytest.approx(3791.0, abs=1.0)
    assert added_mass_eq6(700.0, 3.0, 0.8, 0.4, 0.8, rho=1000.0)[1] == pytest.approx(3716, abs=1)
    assert m22 / MORVARID.m22 > 2.5
    assert m33 > 0


def test_table2_hulls_and_design_damping():
    assert set(HULLS) == {"morvarid", "muske_ashrafiuon_2008", "kjerstad_2009", "morvarid_coupled"}
    assert (MORVARID.m11, MORVARID.m22, MORVARID.m33) == (735.0, 1453.0, 1150.0)
    d = with_design_damping(MORVARID)
    assert (d.du, d.dv, d.dr) == pytest.approx((73.5, 290.6, 575.0))
    assert (d.du2, d.du3) == pytest.approx((MORVARID.du2, MORVARID.du3))
    assert (MUSKE_2008.m11, MUSKE_2008.m22, MUSKE_2008.m33) == (1.69, 1.8, 0.027)
    assert (MUSKE_2008.du, MUSKE_2008.dv, MUSKE_2008.dr) == (2.22, 13.4, 0.05)
    assert (KJERSTAD_2009.m11, KJERSTAD_2009.m22, KJERSTAD_2009.m33) == (25.8, 33.8, 2.7)
    assert (KJERSTAD_2009.du, KJERSTAD_2009.dv, KJERSTAD_2009.dr) == (2.0, 7.0, 0.5)
    for p in HULLS.values():
        p.validate()


def test_straight_running_is_directionally_unstable_above_critical_speed():
    """A property of the paper's model (Table 2 masses, design damping, diagonal D).

    Documented so the guidance and EKF tests know that an open-loop symmetric-thrust run
    only stays straight while it is exactly unperturbed.
    """
    uc = dynamics.critical_speed(MORVARID)
    assert 0.5 < uc < 0.6
    assert np.max(np.linalg.eigvals(dynamics.sway_yaw_matrix(MORVARID, 0.9 * uc)).real) < 0
    assert np.max(np.linalg.eigvals(dynamics.sway_yaw_matrix(MORVARID, 1.185)).real) > 0
    # the linearisation is the Jacobian's (v, r) block at straight motion
    J = dynamics.jacobian(np.array([0, 0, 0, 1.185, 0, 0]), np.zeros(3), MORVARID)
    np.testing.assert_allclose(J[4:, 4:], dynamics.sway_yaw_matrix(MORVARID, 1.185))
    # a tiny yaw-rate perturbation at 2 x 60 N grows into a steady turn
    sim = HullSimulator(x0=[0, 0, 0, 1.185, 0, 1e-4])
    sim.run(100.0, (60.0, 60.0))
    assert abs(sim.state[5]) > 0.1
    # and below the critical speed it dies out
    sim = HullSimulator(x0=[0, 0, 0, 0.45, 0, 1e-2])
    thrust = MORVARID.du * 0.45 + MORVARID.du2 * 0.45**2 + MORVARID.du3 * 0.45**3
    sim.run(100.0, (thrust / 2, thrust / 2))
    assert abs(sim.state[5]) < 1e-3


def test_coupled_hull_is_directionally_stable_where_the_diagonal_one_is_not():
    from morvarid_model.dynamics import critical_speed, sway_yaw_matrix
    from morvarid_model.params import MORVARID_COUPLED

    assert critical_speed(MORVARID) == pytest.approx(0.5627, abs=1e-3)
    assert critical_speed(MORVARID_COUPLED) == pytest.approx(1.84, abs=0.01)  # > survey speeds
    for u0 in (0.5, 1.1, 1.5, 1.8):
        assert np.linalg.eigvals(sway_yaw_matrix(MORVARID_COUPLED, u0)).real.max() < 0
    assert np.linalg.eigvals(sway_yaw_matrix(MORVARID, 1.1)).real.max() > 0
    # the diagonal model refuses cross damping; a hull file round-trips
    with pytest.raises(ValueError, match="diagonal"):
        replace(MORVARID, dvr=1.0).validate()


def test_hull_file_round_trip(tmp_path):
    import yaml
    from morvarid_model.params import MORVARID_COUPLED, hull_to_dict, resolve_hull

    f = tmp_path / "hull.yaml"
    f.write_text(yaml.safe_dump({"hull": hull_to_dict(MORVARID_COUPLED)}))
    assert resolve_hull(str(f)) == MORVARID_COUPLED
    assert resolve_hull("morvarid") == MORVARID
    with pytest.raises(ValueError, match="hull"):
        resolve_hull("nosuch")
    f.write_text("hull: {m11: 700, bogus: 1}\n")
    with pytest.raises(ValueError, match="bogus"):
        resolve_hull(str(f))
