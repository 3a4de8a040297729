"""Mode arbitration and failsafes (the paper's four modes; ArduPilot Rover's failsafes).

Pure logic, no rclpy: the node feeds messages in with explicit times and calls
``step(t)`` at a fixed rate. Sources by priority manual > rc > gui > auto, each a
wrench (or a thrust pair through eq 4) with its own liveness time-out; modes manual,
rc, gui, auto, hold, return, stop; office requests arm and disarm auto and select a
mode; failsafes (link loss, stale odometry, battery, shallow water...) as ArduPilot Rover's. The rules
in full: docs/design/control.md (arbiter.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from morvarid_common.config import param
from morvarid_model.dynamics import thrust_to_tau
from morvarid_model.params import HullParams, resolve_hull

from .point_control import PointControlConfig, PointControlMemory, point_control

SOURCES = ("manual", "rc", "gui", "auto")  # by priority, highest first
MODES = ("manual", "rc", "gui", "auto", "hold", "return", "back_off", "stop")
ACTIONS = ("stop", "hold", "continue")
BATTERY_ACTIONS = ("stop", "return", "hold", "continue")
SHALLOW_ACTIONS = ("back_off", "stop", "hold", "continue")
SEVERITY = {"continue": 0, "hold": 1, "return": 2, "back_off": 3, "stop": 4}
NAV_MODES = ("auto", "hold", "return", "back_off")
OFFICE_MODES = ("auto", "gui", "hold", "stop", "return")
REQUESTS = (
    "start",
    "pause",
    "resume",
    "abort",
    "set_mode",
    "link_lost",
    "clear_failsafe",
    "status",
)


@dataclass(frozen=True)
class ArbiterConfig:
    """Parameters of the mode arbiter (times in s of the node clock)."""

    rate: float = param(20.0, "Hz: rate of control/cmd_wrench, control_mode and the checks")
    hull: str = param(
        "morvarid", "hull parameter set (morvarid_model HULLS) for eq 4 and feed-forward"
    )
    manual_timeout: float = param(0.5, "s without a manual command before manual is lost")
    rc_timeout: float = param(1.5, "s without an RC command before RC is lost (FS_TIMEOUT)")
    gui_timeout: float = param(1.5, "s without a GUI command before the shore link is lost")
    auto_timeout: float = param(0.4, "s without a guidance command before auto is lost")
    manual_loss_action: str = param("continue", "manual lost while driving: stop|hold|continue")
    rc_loss_action: str = param("continue", "RC lost while driving: stop|hold|continue")
    gui_loss_action: str = param("hold", "shore link lost while in gui: stop|hold|continue")
    no_source_action: str = param("stop", "every source lost: stop|hold|continue (= stop)")
    no_source_timeout: float = param(1.5, "s with no live source before no_source_action")
    auto_armed_at_start: bool = param(True, "auto drives without an office start request")
    gui_enabled_at_start: bool = param(True, "gui commands drive without set_mode gui")
    ekf_timeout: float = param(0.5, "s without odometry/filtered before the EKF counts as bad")
    ekf_max_pos_std: float = param(3.0, "m: largest EKF horizontal position std")
    ekf_max_yaw_std: float = param(0.35, "rad: largest EKF yaw std")
    ekf_bad_time: float = param(1.0, "s of bad EKF before its failsafe (FS_EKF)")
    ekf_recover_time: float = param(2.0, "s of good EKF before its failsafe clears")
    ekf_action: str = param("stop", "EKF failsafe: stop|hold|continue")
    gnss_dead_reckoning_time: float = param(20.0, "s without a valid fix the EKF is trusted")
    gnss_action: str = param("stop", "GNSS-lost failsafe: stop|hold|continue")
    battery_low_voltage: float = param(47.6, "V: low battery (14S at 3.4 V/cell); 0 = off")
    battery_low_fraction: float = param(0.2, "low battery state of charge 0..1; 0 = off")
    battery_low_action: str = param("return", "low battery: return|stop|hold|continue")
    battery_critical_voltage: float = param(44.8, "V: critical battery (3.2 V/cell); 0 = off")
    battery_critical_fraction: float = param(0.05, "critical state of charge 0..1; 0 = off")
    battery_critical_action: str = param("stop", "critical battery: stop|hold|continue")
    battery_time: float = param(5.0, "s below a battery threshold before its failsafe (sag)")
    shallow_water_action: str = param(
        "back_off",
        "shallow-water alarm (bathy/shallow_water): back_off (stop, then reverse along the "
        "track, then hold)|stop|hold|continue",
    )
    back_off_distance: float = param(15.0, "m: back_off reverses this far back along the track")
    back_off_speed: float = param(0.3, "m/s: astern speed of back_off")
    back_off_stopped: float = param(0.05, "m/s: surge below this ends back_off's braking")
    geofence_margin: float = param(
        20.0, "m: the geofence is the mission area (mission/plan) plus this; 0 = off"
    )
    geofence_action: str = param("hold", "boat outside the geofence: stop|hold|continue")

    def validate(self) -> None:
        resolve_hull(self.hull)  # a named hull or a hull .yaml file (ValueError if neither)
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate must be > 0, got {self.rate}")
        for name in (
            "manual_timeout",
            "rc_timeout",
            "gui_timeout",
            "auto_timeout",
            "no_source_timeout",
            "ekf_timeout",
            "gnss_dead_reckoning_time",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        for name in ("ekf_bad_time", "ekf_recover_time", "battery_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        for name in ("ekf_max_pos_std", "ekf_max_yaw_std"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        for name in (
            "manual_loss_action",
            "rc_loss_action",
            "gui_loss_action",
            "no_source_action",
            "ekf_action",
            "gnss_action",
            "battery_critical_action",
            "geofence_action",
        ):
            if getattr(self, name) not in ACTIONS:
                raise ValueError(f"{name} must be one of {ACTIONS}, got {getattr(self, name)!r}")
        if self.shallow_water_action not in SHALLOW_ACTIONS:
            raise ValueError(
                f"shallow_water_action must be one of {SHALLOW_ACTIONS}, "
                f"got {self.shallow_water_action!r}"
            )
        for name in ("back_off_distance", "back_off_speed", "back_off_stopped"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        if not (math.isfinite(self.geofence_margin) and self.geofence_margin >= 0):
            raise ValueError(f"geofence_margin must be finite and >= 0, got {self.geofence_margin}")
        if self.battery_low_action not in BATTERY_ACTIONS:
            raise ValueError(
                f"battery_low_action must be one of {BATTERY_ACTIONS}, "
                f"got {self.battery_low_action!r}"
            )
        for name in (
            "battery_low_voltage",
            "battery_critical_voltage",
            "battery_low_fraction",
            "battery_critical_fraction",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")

    def timeout(self, source: str) -> float:
        return getattr(self, f"{source}_timeout")


class Output(NamedTuple):
    """What the arbiter decided at one step."""

    mode: str
    tau_u: float
    tau_r: float
    reason: str
    switched: bool
    failsafes: tuple[str, ...]


class Switch(NamedTuple):
    t: float
    previous: str
    mode: str
    reason: str


class Response(NamedTuple):
    ok: bool
    reason: str


@dataclass
class _Source:
    last_t: float | None = None
    tau_u: float = 0.0
    tau_r: float = 0.0
    count: int = 0


@dataclass
class _Odom:
    t: float
    x: float
    y: float
    psi: float
    u: float
    v: float
    r: float
    pos_std: float
    yaw_std: float


@dataclass
class Counters:
    commands: dict = field(default_factory=lambda: dict.fromkeys(SOURCES, 0))
    bad_commands: int = 0
    bad_odometry: int = 0
    bad_battery: int = 0
    bad_requests: int = 0
    bad_geofence: int = 0
    refused_requests: int = 0
    switches: int = 0
    time_jumps: int = 0
    failsafe_triggers: dict = field(default_factory=dict)


def _finite(*vals: float) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in vals)


class Arbiter:
    """The mode state machine. Feed it with ``command``/``thrust``/``odometry``/``gnss``/
    ``battery``/``request``; call ``step(t)`` at ``cfg.rate``.

    ``switches`` keeps the last 100 mode switches (time, from, to, reason).
    """

    def __init__(
        self,
        cfg: ArbiterConfig | None = None,
        point_cfg: PointControlConfig | None = None,
        hull: HullParams | None = None,
    ):
        self.cfg = cfg or ArbiterConfig()
        self.cfg.validate()
        self.point_cfg = point_cfg or PointControlConfig()
        self.point_cfg.validate()
        self.hull = hull or resolve_hull(self.cfg.hull)
        self.sources = {s: _Source() for s in SOURCES}
        self.counters = Counters()
        self.switches: list[Switch] = []
        self.mode = "stop"
        self.reason = "no command source yet"
        self.auto_armed = bool(self.cfg.auto_armed_at_start)
        self.gui_enabled = bool(self.cfg.gui_enabled_at_start)
        self.office: str | None = None  # office hold/stop/return override
        self.paused = False
        self.latched: dict[str, tuple[str, str]] = {}  # name -> (action, reason)
        self.home: tuple[float, float] | None = None
        self.hold_point: tuple[float, float] | None = None
        self._pc_mem = PointControlMemory()
        self._odom: _Odom | None = None
        self._gnss_t: float | None = None
        self._battery: tuple[float, float, float] | None = None  # t, voltage, fraction
        self._t0: float | None = None
        self._last_t: float | None = None
        self._winner: str | None = None
        self._ever_live = False
        self._last_live_t: float | None = None
        self._ekf_bad_since: float | None = None
        self._ekf_good_since: float | None = None
        self._ekf_fs = False
        self._ekf_reason = ""
        self._low_since: float | None = None
        self._crit_since: float | None = None
        self._target: tuple[float, float] | None = None
        self._shallow = False
        self._trail: list[tuple[float, float]] = []  # odometry positions >= 2 m apart (noise)
        self._back: dict | None = None  # back_off: phase, target, heading
        self.fence = None  # morvarid_common.obstacles.Polygon of the mission area
        self._fence_armed = False
        self._fence_d: float | None = None  # m, distance outside the area (- inside)
        self._fence_path: np.ndarray | None = None

    # ------------------------------------------------------------------ inputs
    def command(self, source: str, t: float, tau_u: float, tau_r: float) -> bool:
        """A wrench from ``source`` at time ``t``. False (and counted) when it is bad."""
        if source not in self.sources or not _finite(t, tau_u, tau_r):
            self.counters.bad_commands += 1
            return False
        s = self.sources[source]
        s.last_t, s.tau_u, s.tau_r = float(t), float(tau_u), float(tau_r)
        s.count += 1
        self.counters.commands[source] += 1
        return True

    def thrust(self, source: str, t: float, t_port: float, t_stbd: float) -> bool:
        """A thrust pair (N) from ``source``: eq 4, tau_r = (T_s - T_p) B/2."""
        if not _finite(t_port, t_stbd):
            self.counters.bad_commands += 1
            return False
        tau = thrust_to_tau(float(t_port), float(t_stbd), self.hull)
        return self.command(source, t, float(tau[0]), float(tau[2]))

    def odometry(
        self,
        t: float,
        x: float,
        y: float,
        psi: float,
        u: float,
        v: float,
        r: float,
        pos_std: float,
        yaw_std: float,
    ) -> bool:
        """An EKF estimate (map ENU, body FLU) and its position / yaw standard deviations."""
        if not _finite(t, x, y, psi, u, v, r) or not (pos_std >= 0 and yaw_std >= 0):
            self.counters.bad_odometry += 1
            return False
        self._odom = _Odom(float(t), x, y, psi, u, v, r, float(pos_std), float(yaw_std))
        if self.home is None:
            self.home = (float(x), float(y))
        tr = self._trail
        if not tr or math.hypot(x - tr[-1][0], y - tr[-1][1]) >= 2.0:
            if self._back is None:  # the track back_off goes back along
                tr.append((float(x), float(y)))
                del tr[:-200]
        self._check_fence(float(x), float(y))
        return True

    def set_geofence(self, area, path=None) -> bool:
        """The mission area (corners, map ENU m) the geofence is built on; None: off.

        The fence is the area, and the planned ``path`` (points) when given (its lead-outs
        and turns may leave the area), plus ``geofence_margin``; it arms once the boat is
        inside the area itself (a boat may start outside and transit in) and latches ``geofence``
        when the boat is then outside. False (and counted) for a bad area."""
        from morvarid_common.obstacles import Polygon

        self._fence_path = None
        if area is None:
            self.fence, self._fence_armed, self._fence_d = None, False, None
            return True
        if path is not None:
            try:
                p = np.asarray(path, float).reshape(-1, 2)
            except (TypeError, ValueError):
                p = np.zeros((0, 2))
            self._fence_path = p[np.all(np.isfinite(p), axis=1)] if len(p) else None
        try:
            pts = tuple((float(p[0]), float(p[1])) for p in area)
        except (TypeError, ValueError, IndexError):
            pts = ()
        if len(pts) < 3 or not all(_finite(*p) for p in pts):
            self.counters.bad_geofence += 1
            return False
        self.fence = Polygon(pts, "mission area", "geofence")
        self._fence_armed = False
        self._fence_d = None
        return True

    def _check_fence(self, x: float, y: float) -> None:
        if self.fence is None or self.cfg.geofence_margin <= 0:
            return
        d = self.fence.distance(x, y)
        if d <= 0.0:
            self._fence_armed = True  # inside the area itself: the fence is live
        p = self._fence_path
        if p is not None and len(p):
            d = min(d, float(np.min(np.hypot(p[:, 0] - x, p[:, 1] - y))))
        self._fence_d = d
        outside = d > self.cfg.geofence_margin
        if outside and self._fence_armed and "geofence" not in self.latched:
            self._count_trigger("geofence")
            if self.cfg.geofence_action != "continue":
                why = f"{d:.1f} m outside the mission area (margin {self.cfg.geofence_margin:g} m)"
                self.latched["geofence"] = (self.cfg.geofence_action, why)

    def gnss(self, t: float, valid: bool) -> None:
        """A GNSS fix at ``t``; ``valid`` when it has a position (status >= STATUS_FIX)."""
        if valid and _finite(t):
            self._gnss_t = float(t)

    def battery(self, t: float, voltage: float, fraction: float = math.nan) -> bool:
        """Battery voltage (V) and state of charge (0..1); either may be NaN (unknown)."""
        known = [v for v in (voltage, fraction) if isinstance(v, int | float) and math.isfinite(v)]
        if not _finite(t) or not known:
            self.counters.bad_battery += 1
            return False
        self._battery = (float(t), float(voltage), float(fraction))
        return True

    def shallow_water(self, t: float, active: bool) -> None:
        """The bathy node's shallow-water alarm (latched failsafe while the action acts)."""
        self._shallow = bool(active)
        if self._shallow and "shallow_water" not in self.latched:
            self._count_trigger("shallow_water")
            if self.cfg.shallow_water_action != "continue":
                reason = "under-keel clearance below the bathy node's min_ukc + alarm_margin"
                self.latched["shallow_water"] = (self.cfg.shallow_water_action, reason)

    # ------------------------------------------------------------------ requests
    def request(self, t: float, req) -> Response:
        """An office request (a dict: {"request": ..., "mode": ...}); answered with a reason."""
        if not isinstance(req, dict) or not isinstance(req.get("request"), str):
            self.counters.bad_requests += 1
            return Response(False, "a request is an object with a string 'request'")
        name = req["request"]
        if name not in REQUESTS:
            self.counters.bad_requests += 1
            return Response(False, f"unknown request {name!r}; known: {', '.join(REQUESTS)}")
        resp = getattr(self, f"_req_{name}")(float(t), req)
        if not resp.ok:
            self.counters.refused_requests += 1
        return resp

    def _nav_problem(self, t: float) -> str | None:
        if self._ekf_fs:
            return f"EKF failsafe active ({self._ekf_reason})"
        if self._gnss_lost(t):
            return "GNSS lost for longer than dead reckoning is trusted"
        return None

    def _battery_problem(self) -> str | None:
        for name in ("battery_critical", "battery_low"):
            if name in self.latched and self._battery_condition(name.split("_")[1]):
                return f"{name.replace('_', ' ')}: {self.latched[name][1]}"
        return None

    def _clear_latches(self) -> None:
        for name in list(self.latched):
            if name.startswith("battery") and self._battery_condition(name.split("_")[1]):
                continue
            if name == "shallow_water" and self._shallow:
                continue
            if name == "geofence" and self._outside_fence():
                continue
            del self.latched[name]
            if name == "shallow_water":
                self._back = None

    def _arm(self, t: float, what: str) -> Response:
        problem = self._nav_problem(t) or self._battery_problem()
        if problem:
            return Response(False, f"cannot {what}: {problem}")
        self._clear_latches()
        self.auto_armed = True
        self.office = None
        self.paused = False
        note = "" if self._live("auto", t) else " (no guidance command yet)"
        return Response(True, f"auto armed{note}")

    def _outside_fence(self) -> bool:
        d = self._fence_d
        return self.fence is not None and d is not None and d > self.cfg.geofence_margin

    def _req_start(self, t: float, req: dict) -> Response:
        resp = self._arm(t, "start")
        if resp.ok and self._odom is not None:
            self.home = (self._odom.x, self._odom.y)
        return resp

    def _req_resume(self, t: float, req: dict) -> Response:
        return self._arm(t, "resume")

    def _req_pause(self, t: float, req: dict) -> Response:
        if not self.auto_armed:
            return Response(False, "nothing to pause: auto is not armed")
        self.office = "hold"
        self.paused = True
        return Response(True, "paused: holding position")

    def _req_abort(self, t: float, req: dict) -> Response:
        self.auto_armed = False
        self.paused = False
        self.office = "stop"
        return Response(True, "aborted: auto disarmed, thrust zero")

    def _req_set_mode(self, t: float, req: dict) -> Response:
        mode = req.get("mode")
        if mode in ("manual", "rc"):
            return Response(
                False, f"{mode} cannot be selected: it takes over while its transmitter is live"
            )
        if mode not in OFFICE_MODES:
            return Response(False, f"mode must be one of {', '.join(OFFICE_MODES)}, got {mode!r}")
        if mode == "auto":
            resp = self._arm(t, "set auto")
            if resp.ok:
                self.gui_enabled = False
            return resp
        if mode in ("hold", "return"):
            problem = self._nav_problem(t)
            if problem:
                return Response(False, f"cannot {mode}: {problem}")
            if self._odom is None:
                return Response(False, f"cannot {mode}: no odometry")
            if mode == "return" and self.home is None:
                return Response(False, "cannot return: no start point known")
        self._clear_latches()
        self.paused = False
        if mode == "gui":
            self.gui_enabled = True
            self.office = None
            return Response(True, "gui enabled")
        self.office = mode
        return Response(True, f"office {mode}")

    def _req_link_lost(self, t: float, req: dict) -> Response:
        self.sources["gui"].last_t = None
        return Response(True, "gui source marked lost")

    def _req_clear_failsafe(self, t: float, req: dict) -> Response:
        before = set(self.latched)
        self._clear_latches()
        left = sorted(self.latched)
        cleared = sorted(before - set(left))
        if left:
            return Response(False, f"still active: {', '.join(left)} (cleared {cleared})")
        return Response(True, f"cleared {cleared}")

    def _req_status(self, t: float, req: dict) -> Response:
        return Response(True, f"mode {self.mode}: {self.reason}")

    # ------------------------------------------------------------------ checks
    def _live(self, source: str, t: float) -> bool:
        s = self.sources[source]
        return s.last_t is not None and (t - s.last_t) <= self.cfg.timeout(source)

    def _gnss_lost(self, t: float) -> bool:
        ref = self._gnss_t if self._gnss_t is not None else self._t0
        return ref is not None and (t - ref) > self.cfg.gnss_dead_reckoning_time

    def _ekf_condition(self, t: float) -> str | None:
        cfg = self.cfg
        o = self._odom
        if o is None:
            if self._t0 is not None and t - self._t0 > cfg.ekf_timeout:
                return "no odometry"
            return None
        if t - o.t > cfg.ekf_timeout:
            return f"odometry {t - o.t:.1f} s old"
        if o.pos_std > cfg.ekf_max_pos_std:
            return f"position std {o.pos_std:.2f} m > {cfg.ekf_max_pos_std:g} m"
        if o.yaw_std > cfg.ekf_max_yaw_std:
            return f"yaw std {o.yaw_std:.3f} rad > {cfg.ekf_max_yaw_std:g} rad"
        return None

    def _update_ekf(self, t: float) -> None:
        bad = self._ekf_condition(t)
        if bad:
            self._ekf_good_since = None
            if self._ekf_bad_since is None:
                self._ekf_bad_since = t
            if not self._ekf_fs and t - self._ekf_bad_since >= self.cfg.ekf_bad_time:
                self._ekf_fs = True
                self._count_trigger("ekf")
            self._ekf_reason = bad
        else:
            self._ekf_bad_since = None
            if self._ekf_fs:
                if self._ekf_good_since is None:
                    self._ekf_good_since = t
                if t - self._ekf_good_since >= self.cfg.ekf_recover_time:
                    self._ekf_fs = False
                    self._ekf_reason = ""

    def _battery_condition(self, level: str) -> str | None:
        if self._battery is None:
            return None
        _, volt, frac = self._battery
        vmin = getattr(self.cfg, f"battery_{level}_voltage")
        fmin = getattr(self.cfg, f"battery_{level}_fraction")
        if vmin > 0 and volt < vmin:
            return f"{volt:.2f} V < {vmin:g} V"
        if fmin > 0 and math.isfinite(frac) and frac < fmin:
            return f"charge {frac:.2f} < {fmin:g}"
        return None

    def _update_battery(self, t: float) -> None:
        for level, attr in (("critical", "_crit_since"), ("low", "_low_since")):
            cond = self._battery_condition(level)
            name = f"battery_{level}"
            if cond is None:
                setattr(self, attr, None)
                continue
            since = getattr(self, attr)
            if since is None:
                setattr(self, attr, t)
                since = t
            if name not in self.latched and t - since >= self.cfg.battery_time:
                self.latched[name] = (getattr(self.cfg, f"{name}_action"), cond)
                self._count_trigger(name)

    def _count_trigger(self, name: str) -> None:
        c = self.counters.failsafe_triggers
        c[name] = c.get(name, 0) + 1

    # ------------------------------------------------------------------ step
    def step(self, t: float) -> Output:
        """Decide the mode and the wrench at time ``t`` (s, node clock)."""
        t = float(t)
        if self._t0 is None:
            self._t0 = t
        if self._last_t is not None and t < self._last_t:
            # the clock went backwards (sim restart, replay loop): forget every time stamp
            self.counters.time_jumps += 1
            for s in self.sources.values():
                s.last_t = None
            self._odom = None
            self._gnss_t = None
            self._t0 = t
            self._ekf_bad_since = self._ekf_good_since = None
            self._last_live_t = None
        self._last_t = t
        cfg = self.cfg
        live = {s: self._live(s, t) for s in SOURCES}
        if any(live.values()):
            self._ever_live = True
            self._last_live_t = t
        # a source that was driving and is now lost
        prev = self._winner
        if prev in ("manual", "rc", "gui") and not live[prev]:
            action = getattr(cfg, f"{prev}_loss_action")
            if action != "continue":
                name = f"{prev}_lost"
                if name not in self.latched:
                    self.latched[name] = (action, f"no {prev} command for {cfg.timeout(prev):g} s")
                    self._count_trigger(name)
            else:
                self._count_trigger(f"{prev}_lost")
        for s in ("manual", "rc", "gui"):
            if live[s]:
                self.latched.pop(f"{s}_lost", None)
        self._update_ekf(t)
        self._update_battery(t)

        mode, reason, winner = self._resolve(t, live)
        self._winner = winner
        tau_u, tau_r = self._wrench(mode, winner)
        switched = mode != self.mode
        if switched:
            self.switches.append(Switch(t, self.mode, mode, reason))
            del self.switches[:-100]
            self.counters.switches += 1
        self.mode, self.reason = mode, reason
        return Output(mode, tau_u, tau_r, reason, switched, self.active_failsafes(t))

    def active_failsafes(self, t: float | None = None) -> tuple[str, ...]:
        names = sorted(self.latched)
        if self._ekf_fs:
            names.append("ekf")
        if t is not None and self._gnss_lost(t):
            names.append("gnss")
        if self._no_source(t):
            names.append("no_source")
        return tuple(names)

    def _no_source(self, t: float | None) -> bool:
        # a driving source's own loss failsafe is the more specific one
        if any(name.endswith("_lost") for name in self.latched):
            return False
        return (
            t is not None
            and self._ever_live
            and self._last_live_t is not None
            and not any(self._live(s, t) for s in SOURCES)
            and t - self._last_live_t >= self.cfg.no_source_timeout
        )

    def _resolve(self, t: float, live: dict) -> tuple[str, str, str | None]:
        cfg = self.cfg
        if live["manual"]:
            return "manual", "manual command live", "manual"
        if live["rc"]:
            return "rc", "RC command live", "rc"
        # the candidate without failsafes
        winner = None
        if self.office is not None:
            mode = self.office
            reason = "paused by the office" if self.paused else f"office {self.office}"
        elif self.gui_enabled and live["gui"]:
            mode, reason, winner = "gui", "GUI command live", "gui"
        elif self.auto_armed and live["auto"]:
            mode, reason, winner = "auto", "guidance command live", "auto"
        else:
            mode = "stop"
            if not self._ever_live:
                reason = "no command source yet"
            elif not self.auto_armed and live["auto"]:
                reason = "auto not armed"
            else:
                reason = "no live command source"
        # failsafes that replace gui and auto (and office modes)
        actions: list[tuple[str, str]] = []
        for name, (action, why) in sorted(self.latched.items()):
            if name == "battery_low" and (
                mode == "gui" or self.office == "stop" or not self._ever_live
            ):
                continue  # a person drives (gui) or the office stopped the boat
            actions.append((action, f"{name}: {why}"))
        if mode == "stop" and winner is None and self._no_source(t):
            a = cfg.no_source_action
            actions.append(("stop" if a == "continue" else a, "no_source: every source lost"))
        act = max(actions, key=lambda a: SEVERITY[a[0]], default=None)
        # an office hold/stop/return is itself an action; a source or nothing is not
        chosen = SEVERITY[mode] if self.office is not None else 0
        if act is not None and SEVERITY[act[0]] > chosen:
            mode, reason, winner = act[0], f"failsafe {act[1]}", None
        # navigation failsafes act on the modes that need the position
        if mode in NAV_MODES:
            nav = []
            if self._ekf_fs:
                nav.append((cfg.ekf_action, f"failsafe ekf: {self._ekf_reason}"))
            if self._gnss_lost(t):
                nav.append((cfg.gnss_action, "failsafe gnss: no valid fix"))
            worst = max(nav, key=lambda a: SEVERITY[a[0]], default=None)
            if worst is not None and worst[0] == "stop":
                mode, reason, winner = "stop", worst[1], None
            elif worst is not None and worst[0] == "hold" and mode != "hold":
                mode, reason, winner = "hold", worst[1], None
        if mode == "return" and self.home is None:
            mode, reason = "hold", reason + " (no start point known: holding)"
        return mode, reason, winner

    def _back_off(self) -> tuple[float, float]:
        """Brake, then astern along the recorded track to ``back_off_distance`` behind the
        alarm point, heading kept (stern first), then hold there (point control)."""
        o, cfg, h = self._odom, self.cfg, self.hull
        if o is None:
            return 0.0, 0.0
        b = self._back
        if b is None:
            b = self._back = {"phase": "brake", "heading": o.psi, "target": self._trail_point()}
        if b["phase"] == "brake" and o.u <= cfg.back_off_stopped:
            b["phase"] = "astern"
        if b["phase"] == "astern":
            tx, ty = b["target"]
            c, sn = math.cos(b["heading"]), math.sin(b["heading"])
            behind = -((tx - o.x) * c + (ty - o.y) * sn)  # m still to go astern
            if behind <= 0.5:
                b["phase"] = "hold"
                self.hold_point = (tx, ty)
        if b["phase"] == "hold":
            if self.hold_point != self._target:
                self._pc_mem.reset()
                self._target = self.hold_point
            out = point_control(
                (o.x, o.y, o.psi, o.u, o.v, o.r), self.hold_point, self.point_cfg,
                self._pc_mem, self.hull,
            )  # fmt: skip
            return out.tau_u, out.tau_r
        # the stern towards the target: the bow points away from it
        if b["phase"] == "astern":
            tx, ty = b["target"]
            psi_d = (
                math.atan2(o.y - ty, o.x - tx)
                if math.hypot(o.x - tx, o.y - ty) > 2.0
                else (b["heading"])
            )
            u_d = -cfg.back_off_speed
        else:
            psi_d, u_d = b["heading"], 0.0
        tau_u = h.du * u_d + 400.0 * (u_d - o.u)
        err = math.remainder(psi_d - o.psi, 2.0 * math.pi)
        tau_r = 600.0 * err - 900.0 * o.r
        return min(max(tau_u, -150.0), 150.0), min(max(tau_r, -135.0), 135.0)

    def _trail_point(self) -> tuple[float, float]:
        """The recorded track's point ``back_off_distance`` back from the boat."""
        o = self._odom
        pts = [(o.x, o.y), *reversed(self._trail)]
        left = self.cfg.back_off_distance
        for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:], strict=False):
            d = math.hypot(x1 - x0, y1 - y0)
            if d >= left:
                f = left / d
                return x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            left -= d
        if len(pts) > 1:
            return pts[-1]
        c, sn = math.cos(o.psi), math.sin(o.psi)  # no track yet: straight astern
        return o.x - c * left, o.y - sn * left

    def _wrench(self, mode: str, winner: str | None) -> tuple[float, float]:
        if mode == "back_off":
            return self._back_off()
        if winner is not None:
            s = self.sources[winner]
            self._target = None
            return s.tau_u, s.tau_r
        if mode in ("hold", "return"):
            if mode == "return":
                target = self.home
            else:
                if self.mode != "hold" or self.hold_point is None:
                    self.hold_point = None
                if self.hold_point is None and self._odom is not None:
                    self.hold_point = (self._odom.x, self._odom.y)
                target = self.hold_point
            if target != self._target:
                self._pc_mem.reset()
                self._target = target
            o = self._odom
            if target is None or o is None:
                return 0.0, 0.0
            out = point_control(
                (o.x, o.y, o.psi, o.u, o.v, o.r), target, self.point_cfg, self._pc_mem, self.hull
            )
            return out.tau_u, out.tau_r
        self._target = None
        return 0.0, 0.0

    # ------------------------------------------------------------------ status
    def status(self, t: float) -> dict:
        """Key values for diagnostics and control/status (JSON-safe)."""
        ages = {}
        for name, s in self.sources.items():
            ages[name] = None if s.last_t is None else round(t - s.last_t, 3)
        return {
            "mode": self.mode,
            "reason": self.reason,
            "failsafes": list(self.active_failsafes(t)),
            "auto_armed": self.auto_armed,
            "gui_enabled": self.gui_enabled,
            "office": self.office,
            "paused": self.paused,
            "source_age": ages,
            "home": None if self.home is None else [round(v, 2) for v in self.home],
            "hold_point": None
            if self.hold_point is None or self.mode not in ("hold", "back_off")
            else [round(v, 2) for v in self.hold_point],
            "shallow_water": self._shallow,
            "back_off": None
            if self._back is None
            else {
                "phase": self._back["phase"],
                "target": [round(v, 2) for v in self._back["target"]],
            },
            "geofence": None
            if self.fence is None or self.cfg.geofence_margin <= 0
            else {
                "armed": self._fence_armed,
                "margin_m": self.cfg.geofence_margin,
                "outside_m": None if self._fence_d is None else round(self._fence_d, 2),
            },
        }
