"""Pure closed loop (simulated): planner + guidance + mixer + the hull simulator, no ROS.

``run_closed_loop(plan, algorithm, ...)`` steps ``morvarid_model.hull_sim.HullSimulator``
(3-DOF eq 2/4/5 with thruster lag, saturation and misalignment, water current) at
``dt`` and runs guidance and the mixer every ``control_dt`` (10 Hz by default, the node
rate), feeding the guidance either the simulated truth state (optionally with white
measurement noise: "truth-fed") or, with ``estimator=``, the real EKF's estimate from
simulated sensors (``morvarid_ekf.in_loop.LoopEstimator``: the sensors' errors of
``sim_hull_node``, the estimator ``ekf_node`` runs), as the graph does. It records the trajectory and the guidance outputs for
``line_stats``. Used by the guidance tests, ``bench/bench_guidance.py`` and the bringup
package. Everything here is simulated.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID, HullParams
from morvarid_model.thrusters import ThrusterParams

from .avoidance import AvoidanceConfig
from .guidance import Guidance, GuidanceConfig
from .mixer import Mixer, MixerConfig
from .path import KIND_CODES
from .planner import Plan

STATE_CODES = {"idle": 0, "transit": 1, "running": 2, "complete": 3}


@dataclass(frozen=True)
class Noise:
    """White measurement noise on the state fed to guidance (1 sigma, SI)."""

    position: float = 0.0
    heading: float = 0.0
    velocity: float = 0.0
    yaw_rate: float = 0.0


@dataclass
class ClosedLoopResult:
    """Samples at the control rate (row k: state when guidance ran the k-th time)."""

    plan: Plan
    algorithm: str
    t: np.ndarray
    states: np.ndarray  # (n, 6) truth [x, y, psi, u, v, r]
    estimates: np.ndarray  # (n, 6) what the guidance was fed (truth-fed: the truth)
    e: np.ndarray  # guidance cross-track error (+ port)
    psi_d: np.ndarray
    u_d: np.ndarray
    wrench: np.ndarray  # (n, 2) tau_u, tau_r from guidance
    thrust_cmd: np.ndarray  # (n, 2) mixer output T_port, T_stbd
    state_code: np.ndarray  # STATE_CODES
    segment_code: np.ndarray  # path.KIND_CODES, -1 for hold/idle
    line: np.ndarray  # survey line index of the segment, -1 turns/transit/hold
    done_time: float | None
    guidance_step_us: float  # mean wall-clock cost of one guidance update
    guidance: Guidance
    estimator: object | None = None
    obstacles: list = field(default_factory=list)  # the world's (simulated truth)
    obstacle_distance: np.ndarray | None = None  # (n_obstacles,) min edge distance, truth
    avoiding: np.ndarray | None = None  # (n,) bool: an avoidance manoeuvre at the sample
    n_tracks: np.ndarray | None = None  # (n,) tracks the guidance was given

    @property
    def gaps(self) -> list[dict]:
        """The skipped stretches of line the guidance reported (``GapRecorder``)."""
        return self.guidance.gaps.report()

    @property
    def xy(self) -> np.ndarray:
        return self.states[:, :2]

    @property
    def final_state(self) -> np.ndarray:
        return self.states[-1]


def default_start(plan: Plan, behind: float = 40.0, right: float = 10.0) -> np.ndarray:
    """A start state near the path start: ``behind`` m before the first point along the
    first line's direction and ``right`` m to starboard of it, heading along, at rest."""
    h = plan.lines[0].heading if plan.lines else 0.0
    p0 = np.asarray(plan.points[0], float)
    d = np.array([math.cos(h), math.sin(h)])
    nl = np.array([-d[1], d[0]])
    p = p0 - behind * d - right * nl
    return np.array([p[0], p[1], h, 0.0, 0.0, 0.0])


def truth_tracks(obstacles, t: float, x: float, y: float, sense_range: float = 30.0) -> list:
    """Tracks straight from the world's obstacles (truth-fed; simulated): every circle
    whose edge is within ``sense_range`` of (x, y), and a polygon as circles along its
    edges (radius 1 m, 1.5 m apart), the ones within range; ids are the obstacle's index
    (times 1000 plus the piece for a polygon)."""
    from morvarid_common.obstacles import Circle, Track

    out = []
    for k, ob in enumerate(obstacles):
        ob = ob.at(t)
        if isinstance(ob, Circle):
            if ob.distance(x, y) <= sense_range:
                out.append(Track(ob.x, ob.y, ob.radius, ob.vx, ob.vy, t, k))
            continue
        pts = np.asarray(ob.points, float)
        j = 0
        for a, b in zip(pts, np.roll(pts, -1, axis=0), strict=True):
            n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / 1.5)))
            for f in np.linspace(0.0, 1.0, n + 1)[:-1]:
                px, py = a + f * (b - a)
                if math.hypot(px - x, py - y) - 1.0 <= sense_range:
                    out.append(Track(float(px), float(py), 1.0, 0.0, 0.0, t, 1000 * k + j))
                j += 1
    return out


def run_closed_loop(
    plan: Plan,
    algorithm: str = "alos",
    *,
    guidance_config: GuidanceConfig | None = None,
    mixer_config: MixerConfig | None = None,
    hull: HullParams = MORVARID,
    thrusters: ThrusterParams | None = None,
    env: EnvironmentParams | None = None,
    x0=None,
    dt: float = 0.05,
    control_dt: float = 0.1,
    t_max: float | None = None,
    noise: Noise | None = None,
    seed: int = 0,
    stop_when_done: bool = True,
    thrust_path=None,
    estimator=None,
    obstacles=None,
    tracker=None,
    avoidance: AvoidanceConfig | None = None,
) -> ClosedLoopResult:
    """Run the simulated closed loop until the mission is done or ``t_max``.

    ``thrust_path(t, T_port, T_stbd) -> (T_port, T_stbd)``, if given, is what the
    mixer's output goes through before the hull gets it (the motor board's PWM
    round trip in bench/bench_board.py); it is called once per control step.

    ``estimator``: None feeds the guidance the truth (plus ``noise``) and the true water
    current; else an object
    with ``observe(sim)`` (called before every simulator step), ``command(t, port,
    stbd)`` and ``state(t)`` (None until it has one: the thrusters then stay at zero),
    such as ``morvarid_ekf.in_loop.LoopEstimator``, and optionally ``water_current(t)``
    (east, north, sigma or None; given to the guidance as ``guidance_node`` gives it
    ``ekf/water_current``); ``dt`` must then be short enough
    for its sensor rates (0.02 s for a 50 Hz IMU).

    ``obstacles``: the world's obstacles (``morvarid_common.obstacles``, or a file path);
    the guidance gets them as tracks each control step, from ``tracker(t, truth_state,
    obstacles) -> list[Track]`` when given (a simulated sensor and its tracker), else
    straight from the truth (``truth_tracks``). The result records the minimum edge
    distance to every obstacle from the true track.
    """
    gcfg = replace(guidance_config or GuidanceConfig(), algorithm=algorithm)
    thr = thrusters or ThrusterParams()
    mcfg = mixer_config or MixerConfig(
        max_thrust=thr.max_thrust, reverse_limit=thr.reverse_ratio * thr.max_thrust
    )
    sim = HullSimulator(
        hull=hull,
        thrusters=thr,
        env=env or EnvironmentParams(),
        dt=dt,
        x0=default_start(plan) if x0 is None else x0,
    )
    guidance = Guidance(gcfg, hull, avoidance)
    if isinstance(obstacles, str | bytes) or hasattr(obstacles, "__fspath__"):
        from morvarid_common.obstacles import load_obstacles

        obstacles = load_obstacles(obstacles)
    obstacles = list(obstacles or [])
    ob_min = np.full(len(obstacles), np.inf)
    mixer = Mixer(mcfg, hull)
    guidance.set_plan(plan, sim.state)
    rng = np.random.default_rng(seed)
    n_sub = max(1, int(round(control_dt / dt)))
    if t_max is None:
        t_max = 2.5 * guidance.track.length / plan.speed + 180.0
    rows: dict[str, list] = {
        k: []
        for k in ("t", "s", "m", "e", "psi_d", "u_d", "w", "th", "st", "seg", "line", "av", "nt")
    }
    cost = 0.0
    calls = 0
    done_time = None
    while sim.t <= t_max:
        s = sim.state
        t = sim.t
        if estimator is not None:
            estimator.observe(sim)
            meas = estimator.state(t)
            if meas is None:
                estimator.command(t, 0.0, 0.0)
                for i in range(n_sub):
                    sim.step(0.0, 0.0)
                    if i + 1 < n_sub:
                        estimator.observe(sim)
                continue
        else:
            meas = s.copy()
        if noise is not None and estimator is None:
            meas[:2] += rng.normal(0.0, noise.position, 2)
            meas[2] += rng.normal(0.0, noise.heading)
            meas[3:5] += rng.normal(0.0, noise.velocity, 2)
            meas[5] += rng.normal(0.0, noise.yaw_rate)
        if estimator is not None and hasattr(estimator, "water_current"):
            cur = estimator.water_current(t)  # as guidance_node gets ekf/water_current
            guidance.set_water_current(*(cur if cur is not None else (None, None)))
        elif estimator is None:  # truth-fed: the true current too, as the state is true
            guidance.set_water_current(*sim.environment.current_tuple(t), 0.0)
        if obstacles or tracker is not None:  # a sensor sees false returns in open water too
            for k, ob in enumerate(obstacles):
                ob_min[k] = min(ob_min[k], ob.at(t).distance(s[0], s[1]))
            if tracker is not None:
                tracks = tracker(t, s, obstacles)
            else:
                tracks = truth_tracks(obstacles, t, s[0], s[1])
            guidance.set_tracks(tracks)
            rows["nt"].append(len(tracks))
        else:
            rows["nt"].append(0)
        c0 = time.perf_counter()
        out = guidance.update(t, meas)
        cost += time.perf_counter() - c0
        calls += 1
        mixer.command(out.tau_u, out.tau_r, t)
        tp, ts = mixer.update(t)
        if estimator is not None:
            estimator.command(t, tp, ts)
        rows["t"].append(t)
        rows["s"].append(s)
        rows["m"].append(meas)
        rows["e"].append(out.e)
        rows["psi_d"].append(out.psi_d)
        rows["u_d"].append(out.u_d)
        rows["w"].append((out.tau_u, out.tau_r))
        rows["th"].append((tp, ts))
        rows["st"].append(STATE_CODES.get(out.state, 0))
        rows["seg"].append(KIND_CODES.get(out.segment, -1))
        rows["line"].append(out.line)
        rows["av"].append(bool(guidance.decision.active))
        if guidance.done and done_time is None:
            done_time = t
            if stop_when_done:
                break
        if thrust_path is not None:
            tp, ts = thrust_path(t, tp, ts)
        for i in range(n_sub):
            sim.step(tp, ts)
            if estimator is not None and i + 1 < n_sub:
                estimator.observe(sim)
            if obstacles and i + 1 < n_sub:
                st = sim.state
                for k, ob in enumerate(obstacles):
                    ob_min[k] = min(ob_min[k], ob.at(sim.t).distance(st[0], st[1]))
    return ClosedLoopResult(
        plan=plan,
        algorithm=algorithm,
        t=np.asarray(rows["t"]),
        states=np.asarray(rows["s"]),
        estimates=np.asarray(rows["m"]),
        e=np.asarray(rows["e"]),
        psi_d=np.asarray(rows["psi_d"]),
        u_d=np.asarray(rows["u_d"]),
        wrench=np.asarray(rows["w"]),
        thrust_cmd=np.asarray(rows["th"]),
        state_code=np.asarray(rows["st"]),
        segment_code=np.asarray(rows["seg"]),
        line=np.asarray(rows["line"]),
        done_time=done_time,
        guidance_step_us=1e6 * cost / max(calls, 1),
        guidance=guidance,
        estimator=estimator,
        obstacles=obstacles,
        obstacle_distance=ob_min,
        avoiding=np.asarray(rows["av"], bool),
        n_tracks=np.asarray(rows["nt"], int),
    )
