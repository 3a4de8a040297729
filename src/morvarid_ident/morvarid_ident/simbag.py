"""Simulated bags of known hulls for identification tests and benches (no DDS).

``record_manoeuvre`` runs the hull simulator (``morvarid_model.hull_sim``) under an
excitation manoeuvre (``manoeuvres``), ``record_survey`` the pure closed loop
(``morvarid_guidance.closed_loop``, a plain survey); ``write_bag`` writes what a boat's
bag holds: the thrust commands (the mixer's output), the odometry (here the truth plus
white noise, not the EKF's) and the simulator's truth topic. Everything written is
labelled ``morvarid.source: simulated``, with the true hull in ``custom_data``.
"""

from __future__ import annotations

import json

import numpy as np
from morvarid_bag.synthetic import QOS, float64_msg, odometry, ser
from morvarid_common import contract
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID, HullParams, hull_to_dict
from morvarid_model.thrusters import THRUSTERS_150N, ThrusterParams

from morvarid_bag import bag as bagmod

from .manoeuvres import Manoeuvre

ODOM = "nav_msgs/msg/Odometry"


def record_manoeuvre(
    manoeuvre: Manoeuvre,
    hull: HullParams = MORVARID,
    thrusters: ThrusterParams = THRUSTERS_150N,
    env: EnvironmentParams | None = None,
    x0=(0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
    dt: float = 0.05,
    control_dt: float = 0.1,
):
    """Run a manoeuvre; returns (t, states, cmd) at the control rate (cmd[k] held to k+1)."""
    sim = HullSimulator(hull, thrusters, env or EnvironmentParams(), dt, x0)
    n_sub = max(1, int(round(control_dt / dt)))
    ts, ss, cs = [], [], []
    while sim.t < manoeuvre.duration - 1e-9:
        cmd = manoeuvre(sim.t, sim.state)
        ts.append(sim.t)
        ss.append(sim.state)
        cs.append(cmd)
        for _ in range(n_sub):
            sim.step(*cmd)
    return np.array(ts), np.array(ss), np.array(cs, dtype=float)


def record_survey(
    hull: HullParams = MORVARID,
    thrusters: ThrusterParams = THRUSTERS_150N,
    env: EnvironmentParams | None = None,
    n_lines: int = 3,
    length: float = 150.0,
    spacing: float = 25.0,
    speed: float = 1.1,
):
    """A plain boustrophedon survey through the pure closed loop (guidance ALOS)."""
    from morvarid_guidance.planner import boustrophedon

    plan = boustrophedon(n_lines, length, spacing, 1.0, 0.0, speed=speed)
    return record_plan(plan, hull, thrusters, env)


def record_plan(plan, hull=MORVARID, thrusters=THRUSTERS_150N, env=None):
    """Any planned mission (a survey, ``planner.excitation_plan``) through the closed loop."""
    from morvarid_guidance.closed_loop import run_closed_loop

    res = run_closed_loop(plan, "alos", hull=hull, thrusters=thrusters, env=env)
    return res.t - res.t[0], res.states, res.thrust_cmd


def write_bag(
    path,
    t: np.ndarray,
    states: np.ndarray,
    cmd: np.ndarray,
    *,
    noise: tuple[float, float, float] = (0.05, 0.005, 0.01),
    seed: int = 1,
    truth: bool = True,
    t0: float = 100.0,
    meta: dict | None = None,
) -> None:
    """A bag of the run: odometry (truth + noise: position m, yaw rad, speed m/s), the
    thrust commands and, with ``truth``, the truth topic; ``meta`` into custom_data."""
    rng = np.random.default_rng(seed)
    n = len(t)
    sp, sh, sv = noise
    est = states + rng.normal(0.0, 1.0, (n, 6)) * np.array([sp, sp, sh, sv, sv, 0.1 * sh])
    custom = {bagmod.SOURCE_KEY: "simulated", "morvarid.generator": "morvarid_ident.simbag"}
    if meta:
        custom["morvarid.ident_truth"] = json.dumps(meta)
    topics = [
        ("/" + contract.ODOMETRY, ODOM),
        ("/" + contract.THRUSTER_PORT, "std_msgs/msg/Float64"),
        ("/" + contract.THRUSTER_STBD, "std_msgs/msg/Float64"),
    ]
    if truth:
        topics.append(("/" + contract.SIM_GROUND_TRUTH, ODOM))
    with bagmod.BagWriter(path, custom_data=custom) as w:
        for name, msgtype in topics:
            w.add_topic(name, msgtype, QOS["reliable"])
        for i in range(n):
            tt = t0 + float(t[i])
            ns = int(round(tt * 1e9))
            w.write("/" + contract.ODOMETRY, ns, ser(odometry(tt, *est[i]), ODOM))
            if truth:
                w.write("/" + contract.SIM_GROUND_TRUTH, ns + 1000,
                        ser(odometry(tt, *states[i]), ODOM))  # fmt: skip
            # the command applied from t on (as the simulator did), logged at t
            w.write("/" + contract.THRUSTER_PORT, ns, float64_msg(cmd[i, 0]))
            w.write("/" + contract.THRUSTER_STBD, ns, float64_msg(cmd[i, 1]))


def truth_meta(hull: HullParams, thrusters: ThrusterParams, env: EnvironmentParams | None):
    """The true hull, thrusters and current of a simulated bag (for its custom_data)."""
    e = env or EnvironmentParams()
    return {
        "hull": hull_to_dict(hull),
        "misalignment": thrusters.misalignment,
        "gain_port": thrusters.gain_port,
        "gain_stbd": thrusters.gain_stbd,
        "current": [e.current_east, e.current_north],
    }
