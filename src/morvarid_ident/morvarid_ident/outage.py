"""A GNSS outage dead-reckoned by the EKF with a given hull (simulated; the bench's and
tests' check that an identified hull predicts better than the default).

``outage_error`` runs the hull simulator (the true hull) under a manoeuvre with the
EKF fed by simulated sensors (``morvarid_ekf.in_loop.LoopEstimator``, the sensors of
``sim_hull_node``), drops every GNSS fix and velocity for ``length`` s from ``start``,
and returns the largest position error of the estimate during the outage (m).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from morvarid_ekf.in_loop import LoopEstimator
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import HullParams
from morvarid_model.thrusters import THRUSTERS_150N

from morvarid_ekf.config import EkfConfig

from . import scenarios
from .manoeuvres import Manoeuvre


def outage_error(
    true_hull: HullParams,
    ekf_hull: str,
    manoeuvre: Manoeuvre,
    start: float = 60.0,
    length: float = 30.0,
    seed: int = 0,
    dt: float = 0.02,
) -> float:
    """Largest estimate-minus-truth distance (m) in the outage; ``ekf_hull`` a hull name
    or a hull.yaml file (``EkfConfig.hull``)."""
    cfg = replace(EkfConfig(), hull=ekf_hull)
    est = LoopEstimator(cfg, seed=seed, gnss_outage=(start, start + length))
    sim = HullSimulator(true_hull, THRUSTERS_150N, scenarios.SEA, dt, (0, 0, 0, 1.0, 0, 0))
    n_sub = int(round(0.1 / dt))
    worst, k = 0.0, 0
    while sim.t < start + length:
        if k % n_sub == 0:
            cmd = manoeuvre(sim.t, sim.state)
            est.command(sim.t, *cmd)
        est.observe(sim)
        sim.step(*cmd)
        k += 1
        if sim.t >= start and k % n_sub == 0:
            x = est.state(sim.t)
            if x is not None:
                worst = max(worst, float(np.hypot(*(x[:2] - sim.state[:2]))))
    return worst
