"""Path-following guidance: the paper's search ball beside LOS, ILOS and ALOS (pure).

``Guidance(config, hull)`` follows a ``planner.Plan``; ``update(t, state)`` takes the
estimated [x, y, psi, u, v, r] and returns a ``GuidanceOutput`` (wrench tau_u, tau_r,
desired heading, cross-track error, progress). States idle -> transit -> running ->
complete. Laws (``config.algorithm``): ``search_ball`` (eq 10-14, ``laws``; reported as
the eq 4 wrench), ``los`` / ``ilos`` / ``alos`` with the heading PID; speed from
``path.TrackPath.speed_profile`` and eq 15's controller. Start, capture, warm starts,
the water current and the end-of-mission hold: docs/design/guidance.md (guidance.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_common.config import param
from morvarid_model.params import HullParams, resolve_hull

from .avoidance import Avoidance, AvoidanceConfig, Decision, GapRecorder
from .laws import (
    ALOS,
    ILOS,
    HeadingController,
    HeadingGains,
    SearchBallGains,
    SpeedController,
    SpeedGains,
    los_heading,
    potential_direction,
    search_ball_points,
    search_ball_thrusts,
    thrusts_to_wrench,
)
from .path import KIND_CODES, TrackPath
from .planner import Plan
from .time_left import TimeLeft, planned_left, time_table

ALGORITHMS = ("search_ball", "los", "ilos", "alos")
STRAIGHT_KINDS = ("transit", "lead_in", "line", "lead_out")


@dataclass(frozen=True)
class GuidanceConfig:
    algorithm: str = param("alos", "guidance law: search_ball | los | ilos | alos")
    rate: float = param(10.0, "Hz, guidance update rate")
    hull: str = param("morvarid", "hull model (morvarid_model.params.HULLS) for feed-forwards")
    lookahead: float = param(8.0, "m, LOS/ILOS/ALOS lookahead distance Delta")
    ilos_sigma: float = param(0.4, "ILOS integral gain sigma (Borhaug et al. 2008)")
    ilos_int_max: float = param(30.0, "m, bound of the ILOS integral state")
    alos_gamma: float = param(0.006, "rad/(m s), ALOS adaptation gain gamma (Fossen 2023)")
    alos_beta_max_deg: float = param(30.0, "deg, ALOS crab-angle estimate bound")
    warm_start: bool = param(True, "warm-start ILOS/ALOS at each line and in turns")
    adapt_max_e: float = param(3.0, "m, ILOS/ALOS adapt only within this cross-track error")
    adapt_max_edot: float = param(
        0.3, "m/s, ILOS/ALOS adapt only while the cross-track rate is below this (not in capture)"
    )
    heading_kp: float = param(600.0, "N m/rad, heading PID proportional gain")
    heading_ki: float = param(30.0, "N m/(rad s), heading PID integral gain")
    heading_kd: float = param(900.0, "N m s/rad, yaw-rate feedback gain")
    heading_i_max: float = param(40.0, "N m, heading integral bound")
    tau_r_max: float = param(135.0, "N m, yaw moment limit")
    model_ff: bool = param(True, "hull-model feed-forwards (damping, Munk and Coriolis terms)")
    speed_kp: float = param(400.0, "N/(m/s), speed proportional gain")
    speed_ki: float = param(40.0, "N/m, speed integral gain")
    speed_i_max: float = param(60.0, "N, speed integral bound")
    tau_u_max: float = param(300.0, "N, surge force limit")
    tau_u_min: float = param(-150.0, "N, most negative (reverse) surge force")
    turn_lat_accel: float = param(0.04, "m/s^2, lateral acceleration in turns (sets turn speed)")
    min_speed: float = param(0.3, "m/s, lowest speed the profile asks for on the path")
    decel: float = param(0.05, "m/s^2, braking before turns and the end")
    end_speed: float = param(0.2, "m/s, speed at the last path point")
    sb_radius: float = param(6.0, "m, search ball radius B_r = 2 L")
    sb_max_radius: float = param(48.0, "m, largest ball when no point is inside B_r")
    sb_max_points: int = param(4, "points the search ball uses (the paper: up to 4)")
    sb_k2: float = param(1.0, "eq 12 attractive gradient k2 (cancels in eq 13)")
    sb_kz: float = param(1.0, "eq 14 z1 per metre of cross-track error")
    sb_kdelta: float = param(1.0, "eq 14 units per degree of |delta - path angle|")
    sb_kpsi: float = param(3.0, "eq 14 units per degree of heading error (the printed 3)")
    sb_force_unit: float = param(5.0, "N of thrust per side per eq 14 unit")
    sb_kr: float = param(2.0, "eq 14 addition: units per deg/s of yaw rate (0 = as printed)")
    transit_distance: float = param(15.0, "m, farther than this from the start: transit leg")
    transit_run_up: float = param(16.0, "m, the transit joins the first straight this far back")
    end_distance: float = param(1.0, "m of remaining path at which the mission is complete")
    hold_radius: float = param(1.5, "m, hold: inside this radius stop and keep heading")
    hold_gain: float = param(0.2, "1/s, hold: approach speed per metre outside the radius")
    hold_speed_max: float = param(0.4, "m/s, hold: approach speed limit")
    hold_reverse_distance: float = param(5.0, "m, hold: a point behind and nearer: reverse")
    stop_speed: float = param(0.1, "m/s, speed over ground counted as stopped")
    stop_yaw_rate: float = param(0.01, "rad/s, yaw rate counted as stopped (heading settled)")
    complete_hold_s: float = param(5.0, "s stopped at the end before the mission is done")
    exit_when_complete: bool = param(False, "exit (code 0) once done (node)")
    odom_timeout: float = param(1.0, "s without odometry before zero wrench and ERROR (node)")
    current_max_sigma: float = param(
        0.05,
        "m/s, use the estimator's water current (feed-forwards, crab warm start) when its "
        "sigma per axis is below this (0 = never)",
    )
    current_timeout: float = param(
        2.0, "s without a water current estimate before it is dropped (node)"
    )

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}")
        resolve_hull(self.hull)  # a named hull or a hull .yaml file (ValueError if neither)
        positive = (
            "rate",
            "lookahead",
            "alos_beta_max_deg",
            "tau_r_max",
            "tau_u_max",
            "turn_lat_accel",
            "min_speed",
            "decel",
            "sb_radius",
            "sb_max_radius",
            "sb_force_unit",
            "transit_distance",
            "transit_run_up",
            "end_distance",
            "adapt_max_e",
            "adapt_max_edot",
            "hold_radius",
            "hold_gain",
            "hold_speed_max",
            "stop_speed",
            "stop_yaw_rate",
            "odom_timeout",
            "current_timeout",
        )
        for name in positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        for name in (
            "ilos_sigma",
            "ilos_int_max",
            "alos_gamma",
            "heading_kp",
            "heading_ki",
            "heading_kd",
            "heading_i_max",
            "speed_kp",
            "speed_ki",
            "speed_i_max",
            "end_speed",
            "sb_k2",
            "sb_kz",
            "sb_kdelta",
            "sb_kpsi",
            "sb_kr",
            "hold_reverse_distance",
            "complete_hold_s",
            "current_max_sigma",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if self.tau_u_min > 0:
            raise ValueError(f"tau_u_min must be <= 0, got {self.tau_u_min}")
        if self.sb_max_points < 1:
            raise ValueError(f"sb_max_points must be >= 1, got {self.sb_max_points}")
        if self.sb_max_radius < self.sb_radius:
            raise ValueError("sb_max_radius must be >= sb_radius")

    def heading_gains(self) -> HeadingGains:
        return HeadingGains(
            kp=self.heading_kp,
            ki=self.heading_ki,
            kd=self.heading_kd,
            i_max=self.heading_i_max,
            tau_max=self.tau_r_max,
            model_ff=self.model_ff,
        )

    def speed_gains(self) -> SpeedGains:
        return SpeedGains(
            kp=self.speed_kp,
            ki=self.speed_ki,
            i_max=self.speed_i_max,
            tau_max=self.tau_u_max,
            tau_min=self.tau_u_min,
            model_ff=self.model_ff,
        )

    def search_ball_gains(self) -> SearchBallGains:
        return SearchBallGains(
            k_z=self.sb_kz,
            k_delta=self.sb_kdelta,
            k_psi=self.sb_kpsi,
            force_unit=self.sb_force_unit,
            k_r=self.sb_kr,
        )


@dataclass
class GuidanceOutput:
    tau_u: float = 0.0
    tau_r: float = 0.0
    psi_d: float = 0.0
    e: float = 0.0  # cross-track error, m, + to port of the path direction
    u_d: float = 0.0
    state: str = "idle"
    segment: str = ""
    line: int = -1  # survey line index (0-based) of the current segment, -1 none
    progress: dict = field(default_factory=dict)


class Guidance:
    """Follow a plan; see the module docstring."""

    def __init__(
        self,
        config: GuidanceConfig | None = None,
        hull: HullParams | None = None,
        avoidance: AvoidanceConfig | None = None,
    ):
        self.cfg = config or GuidanceConfig()
        self.cfg.validate()
        self.avoid = Avoidance(avoidance or AvoidanceConfig())
        self.gaps = GapRecorder(self.avoid.cfg.gap_tolerance)
        self._tracks: list = []
        self.hull = hull or resolve_hull(self.cfg.hull)
        self.heading_ctl = HeadingController(self.cfg.heading_gains(), self.hull)
        self.speed_ctl = SpeedController(self.cfg.speed_gains(), self.hull)
        self.sb_gains = self.cfg.search_ball_gains()
        self.plan: Plan | None = None
        self.track: TrackPath | None = None
        self.state = "idle"
        self._current: np.ndarray | None = None  # ENU water current estimate, m/s
        self._reset_run()

    def set_water_current(self, east=None, north=None, sigma: float = 0.0) -> None:
        """The estimator's water current (ENU, m/s) and its largest sigma per axis.

        The hull model's forces depend on the velocity through the water, the odometry's
        is over ground: in a current the feed-forwards computed from the odometry are
        wrong (0.2 m/s across the lines: the Munk moment's feed-forward off by about
        160 N m, a 10 deg heading error that ILOS/ALOS then have to learn as crab). With
        an estimate (sigma below ``current_max_sigma``) the feed-forwards use u - u_c,
        v - v_c, and a line or turn with no same-direction line to start from gets its
        crab from the current. None, or a sigma above the limit, forgets it (the
        feed-forwards then take the water as still, as without an estimator).
        """
        ok = (
            east is not None
            and north is not None
            and math.isfinite(east)
            and math.isfinite(north)
            and math.isfinite(sigma)
            and sigma <= self.cfg.current_max_sigma
        )
        self._current = np.array([float(east), float(north)]) if ok else None

    def set_tracks(self, tracks) -> None:
        """The tracked obstacles (``morvarid_common.obstacles.Track``, map ENU) to avoid."""
        self._tracks = list(tracks or [])

    @property
    def tracks(self) -> list:
        return list(self._tracks)

    @property
    def water_current(self) -> np.ndarray | None:
        return None if self._current is None else self._current.copy()

    def _relative(self, psi: float, u: float, v: float) -> tuple[float, float, float, float]:
        """(u_r, v_r, u_c, v_c): body velocities through the water and of the current."""
        if self._current is None:
            return u, v, 0.0, 0.0
        c, sn = math.cos(psi), math.sin(psi)
        uc = c * self._current[0] + sn * self._current[1]
        vc = -sn * self._current[0] + c * self._current[1]
        return u - uc, v - vc, uc, vc

    # ------------------------------------------------------------------ plan
    def _reset_run(self) -> None:
        c = self.cfg
        self.ilos = ILOS(lookahead=c.lookahead, sigma=c.ilos_sigma, int_max=c.ilos_int_max)
        self.alos = ALOS(
            lookahead=c.lookahead,
            gamma=c.alos_gamma,
            beta_max=math.radians(c.alos_beta_max_deg),
        )
        self.heading_ctl.reset()
        self.speed_ctl.reset()
        self._hint = 0
        self._t_prev: float | None = None
        self._stopped_since: float | None = None
        self._hold_inside = False
        self._hold_heading = 0.0
        self._memory: list[tuple[float, float]] = []  # (line heading, crab) per finished line
        self._drift = np.zeros(2)  # world-frame drift velocity estimate, m/s
        self._cur_line = -2
        self._cur_straight_angle: float | None = None
        self._eta = TimeLeft()
        self.avoid.reset()
        self.gaps.reset()
        self.decision = Decision(0.0)
        self._t_now = 0.0
        self.done = False
        self.last = GuidanceOutput()

    def set_plan(self, plan: Plan, state=None) -> None:
        """Start following ``plan`` from the boat's ``state`` (or from the path start)."""
        self.plan = plan
        self._reset_run()
        pts = np.asarray(plan.points, float)
        n = len(pts)
        kinds = np.full(n - 1, KIND_CODES["turn"], dtype=int)
        lines = np.full(n - 1, -1, dtype=int)
        for seg in plan.segments:
            kinds[seg.first : seg.last] = KIND_CODES[seg.kind]
            lines[seg.first : seg.last] = -1 if seg.line is None else seg.line
        self._plan_s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        start = 0
        transit = False
        if state is not None:
            first_line_end = next(
                (s.last for s in plan.segments if s.kind == "line"), plan.segments[-1].last
            )
            q = pts[: first_line_end + 1]
            dq = np.hypot(q[:, 0] - state[0], q[:, 1] - state[1])
            start = min(int(np.argmin(dq)), n - 2)
            if dq[start] > self.cfg.transit_distance:
                # far from the path: transit to its first point and use the lead-in
                start, transit = 0, True
            else:
                d = pts[start + 1] - pts[start]
                rel = np.array([state[0], state[1]]) - pts[start]
                side = float(d[0] * rel[1] - d[1] * rel[0]) / max(float(np.hypot(*d)), 1e-12)
                if abs(side) > self.cfg.lookahead:
                    # near a path point but more than a lookahead to the side of its
                    # straight: a capture from there crosses the line's start at an
                    # angle, so join that straight from behind, as from far away. (The
                    # sim profile's start is 15.6 m from the path start and 12 m to the
                    # side: which way it went hung on the first fix's 0.7 m noise.)
                    transit = True
        self._plan_start = start
        tp, tk, tl = pts[start:], kinds[start:], lines[start:]
        self._n_transit = 0
        if transit:
            boat = np.array([float(state[0]), float(state[1])])
            # approach the start along the first straight: a run-up behind it
            d0 = tp[1] - tp[0]
            d0 = d0 / max(float(np.hypot(*d0)), 1e-12)
            legs = [boat, tp[0] - self.cfg.transit_run_up * d0, tp[0]]
            ps = max(plan.point_spacing, 0.5)
            tr = [boat[None, :]]
            for a, b in zip(legs[:-1], legs[1:], strict=True):
                dist = float(np.hypot(*(b - a)))
                if dist < 1e-6:
                    continue
                k = max(1, int(math.ceil(dist / ps)))
                tr.append(a[None, :] + (b - a)[None, :] * np.linspace(0, 1, k + 1)[1:, None])
            tr = np.vstack(tr)[:-1]  # the last one is tp[0]
            m = len(tr)
            if m:
                tp = np.vstack([tr, tp])
                tk = np.concatenate([np.full(m, KIND_CODES["transit"]), tk])
                tl = np.concatenate([np.full(m, -1), tl])
                self._n_transit = m
        self.track = TrackPath(tp, tk, tl)
        self._transit_len = float(self.track.s[self._n_transit])
        c = self.cfg
        self._profile = self.track.speed_profile(
            plan.speed, c.turn_lat_accel, c.min_speed, c.decel, c.end_speed
        )
        self.state = "transit" if self._n_transit else "running"
        # planned time to the end from each track vertex (turn speeds counted)
        self._time_table = time_table(self.track.s, self._profile)
        self._eta.reset()

    # ------------------------------------------------------------------ helpers
    def _law(self):
        return self.alos if self.cfg.algorithm == "alos" else self.ilos

    def _progress(self, proj, u: float) -> dict:
        plan = self.plan
        n_lines = len(plan.lines)
        total = float(self._plan_s[-1])
        left = None
        if self.state == "complete":
            frac, remaining, line = 1.0, 0.0, n_lines
            left = 0.0
        elif proj is None:
            frac, remaining, line = 0.0, total, 1
        else:
            planned = planned_left(self._time_table, proj.index, proj.t)
            left = self._eta.update(self._t_now, planned)
            s_plan = float(self._plan_s[self._plan_start]) + max(0.0, proj.s - self._transit_len)
            frac = min(1.0, s_plan / total) if total > 0 else 1.0
            remaining = max(0.0, self.track.length - proj.s)
            if proj.line >= 0:
                line = proj.line + 1
            else:  # turns and transit count as the line coming next
                nxt = self.track.lines[proj.index :]
                ahead = nxt[nxt >= 0]
                line = int(ahead[0]) + 1 if ahead.size else n_lines
        return {
            "line": int(line),
            "lines": n_lines,
            "fraction": round(float(frac), 4),
            "segment": "hold" if self.state == "complete" else (proj.kind if proj else ""),
            "state": self.state,
            "cte": round(float(self.last.e), 3),
            "remaining_m": round(float(remaining), 2),
            "speed": round(float(u), 3),
            "avoiding": bool(self.decision.active),
            "encounter": self.decision.encounter,
            "gaps": self.gaps.report(),
            **({} if left is None else {"time_left_s": round(float(left), 1)}),
        }

    def _crab_for(self, angle: float) -> float:
        """Crab angle for a path direction: from the estimator's water current when there
        is one, else from the drift estimate learnt on the lines run so far."""
        n_left = np.array([-math.sin(angle), math.cos(angle)])
        u_ref = self.plan.speed if self.plan else 1.0
        w = self._drift if self._current is None else self._current
        return math.asin(max(-0.9, min(0.9, float(w @ n_left) / u_ref)))

    def _learn_drift(self, angle: float, crab: float) -> None:
        n_left = np.array([-math.sin(angle), math.cos(angle)])
        u_ref = self.plan.speed
        w_perp = u_ref * math.sin(crab)
        self._drift = self._drift - float(self._drift @ n_left) * n_left + w_perp * n_left

    def _on_new_straight(self, angle: float) -> None:
        """Warm start of the ILOS/ALOS state when a new line (or its lead-in, or a transit
        leg) in direction ``angle`` begins."""
        law = self._law()
        if self._cur_straight_angle is not None:
            self._memory.append((self._cur_straight_angle, law.crab))
            self._learn_drift(self._cur_straight_angle, law.crab)
        self._cur_straight_angle = angle
        if not self.cfg.warm_start:
            law.set_crab(0.0)
            return
        for heading, crab in reversed(self._memory):
            if abs(wrap_pi(angle - heading)) < math.radians(20):
                law.set_crab(crab)
                return
        law.set_crab(self._crab_for(angle))

    def _transit_key(self, proj) -> int:
        """Straight key of a transit leg: -101 on the run-up (along the first straight),
        -100 on the leg before it.

        The crab learnt on the leg to the run-up point belongs to that leg's direction
        and the one learnt on the run-up to the first line's: before, the whole transit
        was one straight booked under the first leg's direction, so a crab learnt on
        the run-up went into the drift estimate turned by the corner (117 deg from the
        sim profile's start: the opposite sign for line 1). Now the run-up starts from
        the crab the current estimate (or the drift learnt on the first leg) gives for
        its direction, and hands its own crab to the lead-in (same direction)."""
        tr = self.track
        first = tr.angle[min(self._n_transit, tr.n_pieces - 1)]
        aligned = abs(wrap_pi(float(tr.angle[proj.index]) - first)) < math.radians(1.0)
        return -101 if aligned else -100

    # ------------------------------------------------------------------ update
    def update(self, t: float, state) -> GuidanceOutput:
        x, y, psi, u, v, r = (float(a) for a in state[:6])
        dt = 0.0 if self._t_prev is None else min(max(t - self._t_prev, 0.0), 0.5)
        self._t_prev = t
        self._t_now = t
        if self.plan is None or self.track is None:
            self.state = "idle"
            self.last = GuidanceOutput(psi_d=psi)
            return self.last
        if self.state == "complete":
            out = self._hold(t, dt, x, y, psi, u, v, r)
            self.last = out
            out.progress = self._progress(None, u)
            return out
        c = self.cfg
        tr = self.track
        proj = tr.project((x, y), self._hint)
        self._hint = proj.index
        remaining = tr.length - proj.s
        passed_end = proj.index == tr.n_pieces - 1 and proj.t >= 1.0
        if remaining <= c.end_distance or passed_end:
            self.state = "complete"
            self._hold_inside = False
            out = self._hold(t, dt, x, y, psi, u, v, r)
            self.last = out
            out.progress = self._progress(None, u)
            return out
        if proj.index >= self._n_transit:
            self.state = "running"
        straight = proj.kind in STRAIGHT_KINDS
        if proj.kind == "transit":
            key = self._transit_key(proj)
            angle = float(tr.angle[proj.index])  # the leg's, not blended at its corner
        else:
            key = proj.line if proj.line >= 0 else -1
            angle = proj.angle
        if straight and key != self._cur_line:
            self._cur_line = key
            self._on_new_straight(angle)
        elif proj.kind == "turn" and self._cur_line != -1:
            law = self._law()
            if self._cur_straight_angle is not None:
                self._learn_drift(self._cur_straight_angle, law.crab)
            self._cur_line = -1

        # speed reference: interpolate the profile along the piece
        i = proj.index
        u_d = float(self._profile[i] + proj.t * (self._profile[i + 1] - self._profile[i]))
        ur, vr, uc, vc = self._relative(psi, u, v)
        r_d = u * proj.curvature
        e = proj.e
        alg = c.algorithm
        # the law's integrators rest while avoiding and until back on the line
        avoiding = self.decision.active or self.gaps.in_episode
        if alg == "search_ball":
            p = (x, y)
            radius = c.sb_radius
            idx = search_ball_points(tr.points, p, i + 1, radius, c.sb_max_points)
            while idx.size == 0 and radius < c.sb_max_radius:
                radius = min(2.0 * radius, c.sb_max_radius)
                idx = search_ball_points(
                    tr.points, p, i + 1, radius, c.sb_max_points, window=int(4 * radius) + 8
                )
            if idx.size == 0:
                idx = np.array([min(i + 1, len(tr.points) - 1)])
            psi_nom = potential_direction(p, tr.points[idx], c.sb_k2)
        elif alg == "los":
            psi_nom = los_heading(e, proj.angle, c.lookahead)
        elif straight:
            # cross-track rate e' = -x' sin(pi_p) + y' cos(pi_p), (x', y') = R(psi) nu
            xd = u * math.cos(psi) - v * math.sin(psi)
            yd = u * math.sin(psi) + v * math.cos(psi)
            e_dot = -xd * math.sin(proj.angle) + yd * math.cos(proj.angle)
            adapt = abs(e) <= c.adapt_max_e and abs(e_dot) <= c.adapt_max_edot and not avoiding
            psi_nom = self._law().heading(e, proj.angle, dt, adapt=adapt)
        else:  # turn: frozen state, crab along the arc from the drift estimate
            crab = self._crab_for(proj.angle) if c.warm_start else 0.0
            psi_nom = los_heading(e, proj.angle - crab, c.lookahead)
        la = self.avoid.cfg.rejoin_lookahead
        rejoin = avoiding and not self.decision.active and straight and la > 0
        if rejoin:
            # back to the line after an obstacle: a shorter lookahead (avoidance.py)
            crab = self._law().crab if alg in ("ilos", "alos") else 0.0
            psi_nom = los_heading(e, proj.angle - crab, la)
        # the repulsive half of the field and the safety window (avoidance.py)
        drift = (0.0, 0.0) if self._current is None else tuple(self._current)
        dec = self.avoid.step(t, x, y, psi, u, psi_nom, self._tracks, drift)
        self.decision = dec
        self._record_gap(proj)
        u_d *= dec.speed_scale
        tau_u = self.speed_ctl.update(u_d, u, dt, v, r, uc, vc)
        psi_d = dec.heading
        if alg == "search_ball" and not (dec.active or rejoin):
            tp, ts = search_ball_thrusts(
                e, psi_d, psi, proj.angle, 0.5 * tau_u, self.sb_gains, r, r_d
            )
            tau_u, tau_r = thrusts_to_wrench(tp, ts, self.hull)
        else:
            # (the search ball while avoiding and rejoining too: eq 14 knows no heading
            # but the path's; about the avoidance direction it saturated and lost the
            # speed (0.6 m from a buoy), and its heading term slowed the return)
            rd = 0.0 if dec.active else r_d
            tau_r = self.heading_ctl.update(psi_d, psi, r, dt, rd, ur, vr)
        out = GuidanceOutput(
            tau_u=float(tau_u),
            tau_r=float(tau_r),
            psi_d=float(psi_d),
            e=float(e),
            u_d=u_d,
            state=self.state,
            segment=proj.kind,
            line=proj.line,
        )
        self.last = out
        out.progress = self._progress(proj, u)
        return out

    def _record_gap(self, proj) -> None:
        """Skipped stretches of the survey lines while avoiding (``GapRecorder``)."""
        if proj.kind == "line" and 0 <= proj.line < len(self.plan.lines):
            ln = self.plan.lines[proj.line]
            d = np.array([math.cos(ln.heading), math.sin(ln.heading)])
            s_line = float((np.asarray(proj.foot) - ln.start) @ d)
            self.gaps.update(self.decision.active, proj.line, s_line, ln.length, proj.e)
        else:
            self.gaps.update(self.decision.active, -1, 0.0, 0.0, proj.e)

    # ------------------------------------------------------------------ hold
    def _hold(self, t, dt, x, y, psi, u, v, r) -> GuidanceOutput:
        c = self.cfg
        target = self.track.points[-1]
        dx, dy = float(target[0] - x), float(target[1] - y)
        d = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx)
        if self._hold_inside and d > c.hold_radius + 0.5:
            self._hold_inside = False
        elif not self._hold_inside and d <= c.hold_radius:
            self._hold_inside = True
            self._hold_heading = psi
        if self._hold_inside:
            psi_d, u_d = self._hold_heading, 0.0
        else:
            err = wrap_pi(bearing - psi)
            approach = min(c.hold_speed_max, c.hold_gain * max(0.0, d - c.hold_radius))
            if abs(err) <= math.radians(100) or d > c.hold_reverse_distance:
                psi_d = bearing
                u_d = approach * max(0.0, math.cos(err))
            else:  # close behind: back up to it, stern first
                psi_d = wrap_pi(bearing + math.pi)
                u_d = -min(approach, 0.5 * c.hold_speed_max)
        ur, vr, uc, vc = self._relative(psi, u, v)
        tau_u = self.speed_ctl.update(u_d, u, dt, v, r, uc, vc)
        tau_r = self.heading_ctl.update(psi_d, psi, r, dt, 0.0, ur, vr)
        speed = math.hypot(u, v)
        if speed < c.stop_speed and abs(r) < c.stop_yaw_rate:
            if self._stopped_since is None:
                self._stopped_since = t
            if t - self._stopped_since >= c.complete_hold_s:
                self.done = True
        else:
            self._stopped_since = None
        # cross-track error of the last line for the telemetry
        last = self.plan.lines[-1] if self.plan.lines else None
        e = 0.0
        if last is not None:
            hd = last.heading
            e = -(x - last.end[0]) * math.sin(hd) + (y - last.end[1]) * math.cos(hd)
        return GuidanceOutput(
            tau_u=float(tau_u),
            tau_r=float(tau_r),
            psi_d=float(psi_d),
            e=float(e),
            u_d=u_d,
            state="complete",
            segment="hold",
            line=len(self.plan.lines) - 1,
        )
