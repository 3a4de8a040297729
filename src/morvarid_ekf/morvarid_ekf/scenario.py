"""Closed-loop scenarios (simulated): one run of the pure closed loop, scored per line.

``Scenario`` is what a sweep varies (law, water current, thruster misalignment, seed,
the estimator in the loop or truth-fed, the mission); ``run_scenario`` runs it in
``morvarid_guidance.closed_loop.run_closed_loop`` (the real hull simulator, EKF, guidance and mixer code,
no DDS) and scores it with ``morvarid_guidance.line_stats`` (Table 3 per line, the first ``skip_start`` m
of each line left out). Shared by ``bench/bench_guidance.py`` and ``morvarid_campaign``.
The mission is a file name (``config/missions/``), the mission's YAML text, or None for
``planner.boustrophedon(lines, length, spacing)``. Everything here is simulated.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
from morvarid_guidance.closed_loop import run_closed_loop
from morvarid_guidance.line_stats import line_statistics
from morvarid_guidance.mission import load_mission, parse_mission
from morvarid_guidance.mission_file import resolve_mission_file
from morvarid_guidance.planner import Plan, boustrophedon, plan_survey
from morvarid_model.environment import EnvironmentParams
from morvarid_model.thrusters import ThrusterParams

from .config import EkfConfig
from .in_loop import LoopEstimator

ALGORITHMS = ("search_ball", "los", "ilos", "alos")
SKIP_START = 10.0  # m left out at each line start (the report's lead-in)
FIELD_MISSION = "caspian_field.yaml"


@dataclass(frozen=True)
class Scenario:
    """One simulated closed-loop run (SI units; the misalignment in degrees)."""

    algorithm: str = "alos"
    current_east: float = 0.0
    current_north: float = 0.0
    misalignment_deg: float = 0.0
    seed: int = 0
    estimator: bool = True  # the real EKF from simulated sensors; False: truth-fed
    mission: str | None = FIELD_MISSION  # file name, YAML text, or None (boustrophedon)
    lines: int = 3
    length: float = 150.0
    spacing: float = 25.0
    speed: float = 1.1
    dt: float = 0.02
    skip_start: float = SKIP_START
    obstacles: str | None = None  # an obstacle file (morvarid_common.obstacles), truth-fed

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}")
        for name in ("current_east", "current_north", "misalignment_deg", "length", "dt"):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
        if self.mission is None and not (self.lines >= 1 and self.length > self.skip_start):
            raise ValueError("boustrophedon needs lines >= 1 and length > skip_start")

    def plan(self) -> Plan:
        return scenario_plan(self.mission, self.lines, self.length, self.spacing, self.speed)


@functools.lru_cache(maxsize=16)
def scenario_plan(
    mission: str | None, lines: int, length: float, spacing: float, speed: float
) -> Plan:
    """The plan of a scenario's mission (cached: a sweep plans each mission once)."""
    if mission is None:
        return boustrophedon(int(lines), float(length), float(spacing), speed=float(speed))
    if "\n" in mission or mission.lstrip().startswith("{"):
        return plan_survey(parse_mission(mission))
    return plan_survey(load_mission(resolve_mission_file(mission)))


def run_scenario(sc: Scenario) -> dict:
    """Run ``sc``; per-line true cross-track RMSE and port-frame mean, fixed-frame
    mean (+ toward line 1's port side), the estimate's RMSE (what guidance saw), the
    line directions, and with the estimator the EKF's and the raw fixes' horizontal
    position error RMS on the lines; ``done`` (s) is None when the mission did not end.
    With ``obstacles`` also ``obstacle_min`` (m, true track to each edge) and ``gaps``."""
    sc.validate()
    p = sc.plan()
    est = LoopEstimator(EkfConfig(), seed=sc.seed) if sc.estimator else None
    c0 = time.perf_counter()
    r = run_closed_loop(
        p,
        sc.algorithm,
        env=EnvironmentParams(
            current_east=sc.current_east, current_north=sc.current_north, seed=sc.seed
        ),
        thrusters=ThrusterParams(misalignment=math.radians(sc.misalignment_deg)),
        dt=sc.dt,
        estimator=est,
        obstacles=sc.obstacles,
    )
    wall = time.perf_counter() - c0
    lines = np.where(r.segment_code == 2, r.line, -1)
    true = line_statistics(r.xy, p, lines, skip_start=sc.skip_start)
    fixed = line_statistics(r.xy, p, lines, skip_start=sc.skip_start, frame="fixed")
    seen = line_statistics(r.estimates[:, :2], p, lines, skip_start=sc.skip_start)
    out = {
        "wall": wall,
        "done": r.done_time,
        "true_rmse": [s.rmse for s in true],
        "true_mean": [s.mean for s in true],
        "fixed_mean": [s.mean for s in fixed],
        "est_rmse": [s.rmse for s in seen],
        "dirs": [s.direction for s in true],
    }
    if sc.obstacles:  # the true track's smallest edge distance to each obstacle, the gaps
        out["obstacle_min"] = [float(d) for d in r.obstacle_distance]
        out["gaps"] = r.gaps
    if est is not None:
        on = r.segment_code == 2
        pe = r.estimates[on, :2] - r.xy[on]
        out["ekf_pos"] = float(math.sqrt(np.mean(np.sum(pe * pe, axis=1))))
        out["raw_pos"] = est.raw_fix_rms
    return out
