"""The chain live, one sounding at a time (pure; ``bathy_node`` is its ROS adapter).

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.live``.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from morvarid_common.config import param

from . import uncertainty, vertical
from .vessel import VesselConfig


@dataclass(frozen=True)
class LiveConfig:
    vessel_file: str = param("", "vessel file (default: the simulated boat's)")
    min_ukc: float = param(1.0, "m: under-keel clearance the boat must keep")
    alarm_margin: float = param(
        0.5,
        "m above min_ukc at which the alarm is raised: the arbiter's back-off stops the boat "
        "before the clearance reaches min_ukc (braking distance times the seabed's slope)",
    )
    keel_draft: float = param(0.35, "m: deepest point of the hull below the waterline")
    hysteresis: float = param(0.2, "m above min_ukc before the alarm clears")
    alarm_count: int = param(3, "clean soundings in a row below min_ukc to raise the alarm")
    clear_count: int = param(10, "clean soundings in a row above the hysteresis to clear")
    grid_resolution: float = param(5.0, "m: coarse live grid cell")
    grid_cells: int = param(200, "cells per side of the live grid")
    depth_min: float = param(0.0, "m: depth shown as 0 in the grid message")
    depth_max: float = param(25.0, "m: depth shown as 100 in the grid message")
    median_window: int = param(11, "soundings of one sounder in the running median")
    spike_k: float = param(3.0, "spike: |z - running median| above this many TVU")
    max_pose_gap: float = param(0.5, "s: largest pose gap (or extrapolation) accepted")
    max_extrapolation: float = param(0.2, "s a ping may be newer than the last pose")
    pose_window: float = param(10.0, "s of odometry kept")
    grid_period: float = param(2.0, "s between bathy/grid messages (bathy_node)")

    def validate(self) -> None:
        for k in ("min_ukc", "alarm_margin", "keel_draft", "hysteresis", "max_pose_gap",
                  "max_extrapolation"):  # fmt: skip
            if not (math.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise ValueError(f"{k} must be finite and >= 0")
        if not (self.grid_resolution > 0 and 2 <= self.grid_cells <= 4000):
            raise ValueError("grid_resolution > 0 and grid_cells 2..4000")
        if not self.depth_max > self.depth_min:
            raise ValueError("depth_max must exceed depth_min")
        if self.alarm_count < 1 or self.clear_count < 1 or self.median_window < 1:
            raise ValueError("alarm_count, clear_count and median_window must be >= 1")
        if not (self.spike_k > 0 and self.pose_window > 0 and self.grid_period > 0):
            raise ValueError("spike_k, pose_window and grid_period must be > 0")


@dataclass
class Sounding:
    sounder: str
    t: float  # ping time
    x: float  # map east
    y: float  # map north
    depth: float  # below the chart datum, m (+ down)
    tvu95: float
    thu95: float
    flag: str  # "" when clean, else the reason
    ukc: float


@dataclass
class LiveCounters:
    soundings: int = 0
    clean: int = 0
    flagged: dict = field(default_factory=dict)
    bad_input: int = 0
    outside_grid: int = 0
    alarms: int = 0


class LiveBathy:
    def __init__(self, vessel: VesselConfig, cfg: LiveConfig | None = None):
        self.cfg = cfg or LiveConfig()
        self.cfg.validate()
        self.vessel = vessel
        self.tr = {t.name: t for t in vessel.transducers}
        self.ref = np.asarray(vessel.reference_lever_arm(), float)
        self.poses: deque = deque()  # (t, x, y, yaw, var_x, var_y, cov_xy, var_yaw, vx, vy)
        self.recent = {n: deque(maxlen=self.cfg.median_window) for n in self.tr}
        n = self.cfg.grid_cells
        self.sum = np.zeros((n, n))
        self.count = np.zeros((n, n), dtype=np.int64)
        self.origin: tuple[float, float] | None = None  # south-west corner, map m
        self.counters = LiveCounters()
        self.alarm = False
        self.last_ukc = math.nan
        self._below = 0
        self._above = 0

    # ------------------------------------------------------------------ inputs
    def odometry(self, t, x, y, yaw, var_x, var_y, cov_xy, var_yaw, vx, vy) -> bool:
        vals = (t, x, y, yaw, vx, vy)
        if not all(math.isfinite(v) for v in vals):
            self.counters.bad_input += 1
            return False
        if self.poses and t < self.poses[-1][0]:
            self.poses.clear()  # the clock went back (a sim restart)
        self.poses.append((t, x, y, yaw, var_x, var_y, cov_xy, var_yaw, vx, vy))
        while self.poses and self.poses[0][0] < t - self.cfg.pose_window:
            self.poses.popleft()
        return True

    def _pose_at(self, t: float):
        if not self.poses:
            return None
        ts = [p[0] for p in self.poses]
        i = bisect.bisect_left(ts, t)
        if i == len(ts):
            p = self.poses[-1]
            dt = t - p[0]
            if dt > self.cfg.max_extrapolation:
                return None
            return (p[1] + p[8] * dt, p[2] + p[9] * dt, p[3], *p[4:])
        if i == 0:
            return None if ts[0] - t > 1e-9 else self.poses[0][1:]
        a, b = self.poses[i - 1], self.poses[i]
        if b[0] - a[0] > self.cfg.max_pose_gap:
            return None
        w = (t - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 0.0
        dyaw = math.remainder(b[3] - a[3], 2 * math.pi)
        lin = [a[k] + w * (b[k] - a[k]) for k in (1, 2)]
        return (lin[0], lin[1], a[3] + w * dyaw, *a[4:])

    def sounding(self, name: str, stamp: float, published: float) -> Sounding | None:
        """One depth from sounder ``name`` (the driver's Range); None when unusable."""
        tr = self.tr.get(name)
        if tr is None or not (math.isfinite(stamp) and math.isfinite(published)):
            self.counters.bad_input += 1
            return None
        t = stamp - tr.latency
        pose = self._pose_at(t)
        self.counters.soundings += 1
        below = float(vertical.below_transducer(published, tr.published_offset))
        if pose is None:
            return self._flagged(name, t, math.nan, math.nan, below + tr.draft, 0, 0, "no_pose")
        x, y, yaw, var_x, var_y, cov_xy, var_yaw, vx, vy = pose
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = tr.lever_arm[0] - self.ref[0], tr.lever_arm[1] - self.ref[1]
        ex, ny = x + c * lx - s * ly, y + s * lx + c * ly
        speed = math.hypot(vx, vy)
        sq = float(vertical.squat(speed, self.vessel.squat_speeds, self.vessel.squat_values))
        wl = self.vessel.water_level
        level = wl.constant if wl.source == "constant" else 0.0
        z_ws = below + tr.draft + sq
        depth = z_ws - level
        bud = self.vessel.budget
        sig_v, _ = uncertainty.vertical_sigma(
            below, a=tr.sigma_a, b=tr.sigma_b, sigma_c=self.vessel.sound_speed.sigma_sound_speed,
            c=tr.set_sound_speed, draft=bud.draft, squat=bud.squat, heave=bud.heave,
            water_level=wl.sigma,
        )  # fmt: skip
        syaw = math.sqrt(var_yaw) if math.isfinite(var_yaw) and var_yaw > 0 else bud.heading
        sig_h, _ = uncertainty.horizontal_sigma(
            var_x=var_x, var_y=var_y, cov_xy=cov_xy, fallback=bud.horizontal_position,
            yaw=yaw, lever_x=lx, lever_y=ly, sigma_yaw=syaw, lever_sigma=bud.lever_arm,
            speed=speed, sigma_latency=bud.latency,
        )  # fmt: skip
        tvu, thu = float(uncertainty.tvu95(sig_v)), float(uncertainty.thu95(sig_h))
        if not tr.min_range <= below <= tr.max_range:
            return self._flagged(name, t, ex, ny, depth, tvu, thu, "range")
        recent = self.recent[name]
        med = float(np.median(recent)) if len(recent) >= 3 else depth
        recent.append(depth)
        ukc = z_ws - self.cfg.keel_draft
        if abs(depth - med) > self.cfg.spike_k * tvu:
            # kept out of the grid, not out of the alarm: on a steep shoal the running
            # median lags the trend and flags every sounding (alarm_count in a row still
            # has to agree, so an isolated spike does not raise it)
            self._ukc(ukc)
            return self._flagged(name, t, ex, ny, depth, tvu, thu, "spike")
        self.counters.clean += 1
        self._grid_add(ex, ny, depth)
        self._ukc(ukc)
        return Sounding(name, t, ex, ny, depth, tvu, thu, "", ukc)

    def _flagged(self, name, t, x, y, depth, tvu, thu, why) -> Sounding:
        self.counters.flagged[why] = self.counters.flagged.get(why, 0) + 1
        return Sounding(name, t, x, y, depth, tvu, thu, why, math.nan)

    # ------------------------------------------------------------------ grid, alarm
    def _grid_add(self, x: float, y: float, depth: float) -> None:
        r, n = self.cfg.grid_resolution, self.cfg.grid_cells
        if self.origin is None:
            self.origin = (math.floor(x / r) * r - n // 2 * r, math.floor(y / r) * r - n // 2 * r)
        col = int(math.floor((x - self.origin[0]) / r))
        row = int(math.floor((y - self.origin[1]) / r))
        if not (0 <= row < n and 0 <= col < n):
            self.counters.outside_grid += 1
            return
        self.sum[row, col] += depth
        self.count[row, col] += 1

    def _ukc(self, ukc: float) -> None:
        self.last_ukc = ukc
        cfg = self.cfg
        level = cfg.min_ukc + cfg.alarm_margin
        if ukc < level:
            self._below += 1
            self._above = 0
        elif ukc > level + cfg.hysteresis:
            self._above += 1
            self._below = 0
        if not self.alarm and self._below >= cfg.alarm_count:
            self.alarm = True
            self.counters.alarms += 1
        elif self.alarm and self._above >= cfg.clear_count:
            self.alarm = False

    def grid_values(self) -> np.ndarray:
        """Rows south to north (OccupancyGrid order), int8: -1 no data, else depth scaled
        0..100 over depth_min..depth_max."""
        cfg = self.cfg
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = self.sum / self.count
        scaled = np.clip(
            np.round(100 * (mean - cfg.depth_min) / (cfg.depth_max - cfg.depth_min)), 0, 100
        )
        return np.where(self.count > 0, scaled, -1).astype(np.int8)

    def status(self) -> tuple[int, str, dict]:
        """(level 0/1/2, message, values) for diagnostics."""
        c = self.counters
        values = {"soundings": c.soundings, "clean": c.clean, "bad_input": c.bad_input,
                  "outside_grid": c.outside_grid, "alarms": c.alarms,
                  "ukc_m": round(self.last_ukc, 3) if math.isfinite(self.last_ukc) else "none",
                  "min_ukc_m": self.cfg.min_ukc, "alarm_ukc_m": self.cfg.min_ukc + self.cfg.alarm_margin, "cells_with_data": int((self.count > 0).sum())}  # fmt: skip
        values |= {f"flagged_{k}": v for k, v in sorted(c.flagged.items())}
        if self.alarm:
            return (
                2,
                f"SHALLOW WATER: under-keel clearance {self.last_ukc:.2f} m < "
                f"{self.cfg.min_ukc + self.cfg.alarm_margin:g} m (min_ukc + alarm_margin)",
                values,
            )
        if c.bad_input:
            return 1, f"{c.bad_input} bad inputs refused", values
        return 0, "ok", values
