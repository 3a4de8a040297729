"""The simulated boat and its devices, one fixed step at a time (pure; no rclpy, no I/O).

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.engine``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from morvarid_common import geodesy
from morvarid_common.framing import tag_block
from morvarid_model.battery import Battery, BatteryParams
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import resolve_hull
from morvarid_model.seabed import ShelfParams, make_seabed
from morvarid_model.thrusters import ThrusterParams

from morvarid_model import sounder

from . import sentences as nm
from .config import DEVICES, SONARS, SimConfig, parse_bumps, parse_dropouts, parse_windows
from .sensors import GnssError, imu_truth, sonar_position


@dataclass
class DeviceCounters:
    sentences: int = 0
    corrupted: int = 0
    truncated: int = 0
    suppressed: int = 0  # not emitted: device absent or GNSS outage (silent)


@dataclass
class EngineCounters:
    devices: dict = field(default_factory=lambda: {d: DeviceCounters() for d in DEVICES})
    outage_epochs: int = 0
    # what the simulated sounders did per ping (ok, dropout, spike, double_echo)
    sonar_events: dict = field(default_factory=dict)


def build_models(cfg: SimConfig):
    """(HullSimulator, Battery, seabed) from the configuration."""
    thr = ThrusterParams(
        max_thrust=cfg.thruster_max,
        reverse_ratio=cfg.thruster_reverse_ratio,
        time_constant=cfg.thruster_time_constant,
        deadband=cfg.thruster_deadband,
        misalignment=math.radians(cfg.thruster_misalignment_deg),
        gain_port=cfg.thruster_gain_port,
        gain_stbd=cfg.thruster_gain_stbd,
    )
    env = EnvironmentParams(
        current_east=cfg.current_east,
        current_north=cfg.current_north,
        current_var_amplitude=cfg.current_var_amplitude,
        current_var_period=cfg.current_var_period,
        gust_force=cfg.gust_force,
        gust_moment=cfg.gust_moment,
        wave_force=cfg.wave_force,
        wave_moment=cfg.wave_moment,
        water_temp=cfg.water_temp,
        water_temp_amplitude=cfg.water_temp_amplitude,
        seed=cfg.env_seed,
    )
    x0 = [cfg.x0[0], cfg.x0[1], cfg.yaw0, cfg.u0, 0.0, 0.0]
    sim = HullSimulator(resolve_hull(cfg.hull), thr, env, cfg.dt, x0)
    battery = Battery(
        BatteryParams(
            capacity_wh=cfg.battery_capacity_wh,
            initial_soc=cfg.battery_initial_soc,
            hotel_power=cfg.battery_hotel_power,
            charge_power=cfg.battery_charge_power,
        )
    )
    seabed = make_seabed(
        cfg.seabed_file,
        cfg.seabed_east0,
        cfg.seabed_north0,
        cfg.seabed_spacing,
        ShelfParams(
            depth0=cfg.seabed_depth0,
            slope_north=cfg.seabed_slope_north,
            relief_amplitude=cfg.seabed_relief,
            seed=cfg.seabed_seed,
            bumps=parse_bumps(cfg.seabed_bumps),
        ),
    )
    return sim, battery, seabed


class SimEngine:
    """Hull + battery + devices + faults, advanced by ``step``."""

    BATTERY_EVERY = 10  # battery drained every 10 steps with the thrust at that time

    def __init__(self, cfg: SimConfig):
        cfg.validate()
        self.cfg = cfg
        self.sim, self.battery, self.seabed = build_models(cfg)
        self.dt = cfg.dt
        self.every = {
            "gnss": cfg.every(cfg.gnss_rate),
            "compass": cfg.every(cfg.compass_rate),
            "imu": cfg.every(cfg.imu_rate),
            "sonar": cfg.every(cfg.sonar_rate),
        }
        lag = 1 if cfg.stagger_devices else 0  # steps after the IMU's phase
        self.phase = {"gnss": lag, "compass": lag, "imu": 0, "sonar": lag}
        rngs = {d: np.random.default_rng([cfg.noise_seed, i]) for i, d in enumerate(DEVICES)}
        self._noise = rngs
        self._fault_rng = {
            d: np.random.default_rng([cfg.fault_seed, i]) for i, d in enumerate(DEVICES)
        }
        self.gnss_error = GnssError(
            cfg.gnss_noise,
            cfg.gnss_bias_sigma,
            cfg.gnss_bias_tau,
            cfg.gnss_alt_noise,
            cfg.gnss_vel_noise,
            rngs["gnss"],
        )
        self.outages = parse_windows(cfg.gnss_outages)
        self.dropouts = parse_dropouts(cfg.device_dropouts)
        hit = set(DEVICES) if "all" in cfg.fault_devices else set(cfg.fault_devices)
        self._fault_on = {d: d in hit for d in DEVICES}
        self._faulty = cfg.corrupt_rate > 0 or cfg.truncate_rate > 0
        self.present = {d: True for d in DEVICES}
        self.counters = EngineCounters()
        self._offsets = {
            "sonar_port": tuple(cfg.sonar_port_xy),
            "sonar_center": tuple(cfg.sonar_center_xy),
            "sonar_stbd": tuple(cfg.sonar_stbd_xy),
        }
        self._sounder = cfg.sounder_errors()
        self._gross_rng = {
            d: np.random.default_rng([cfg.noise_seed, 100 + i]) for i, d in enumerate(DEVICES)
        }
        self._update_presence(self.sim.t)

    # ------------------------------------------------------------------ queries
    @property
    def t(self) -> float:
        return self.sim.t

    def utc(self, t: float | None = None) -> float:
        return self.cfg.start_epoch + (self.sim.t if t is None else t)

    def in_outage(self, t: float) -> bool:
        return any(t1 <= t < t2 for t1, t2 in self.outages)

    def geodetic(self, east: float, north: float, up: float = 0.0):
        c = self.cfg
        lat, lon, alt = geodesy.enu_to_geodetic(
            east, north, up, (c.datum_lat, c.datum_lon, c.datum_alt)
        )
        return float(lat), float(lon), float(alt)

    def depth_at(self, name: str) -> float:
        """True water depth (m, below the surface) under sounder ``name`` now."""
        x, y, psi = self.sim.state[:3]
        e, n = sonar_position(x, y, psi, self._offsets[name])
        return float(self.seabed.depth(e, n))

    # ------------------------------------------------------------------ step
    def step(self, cmd_port: float, cmd_stbd: float) -> list[tuple[str, bytes]]:
        """Advance one dt; return [(device, bytes)] the devices emit at the new time."""
        if self.battery.depleted:
            cmd_port = cmd_stbd = 0.0
        sim = self.sim
        sim.step(cmd_port, cmd_stbd)
        k = sim.steps
        if k % self.BATTERY_EVERY == 0:
            self._drain(self.BATTERY_EVERY * self.dt)
        ev, ph = self.every, self.phase
        due = {d: (k - ph[d]) % ev[d] == 0 for d in ("gnss", "compass", "imu", "sonar")}
        if not any(due.values()):
            return []
        t = sim.t
        if self.dropouts:
            self._update_presence(t)
        out: list[tuple[str, list[str]]] = []
        if due["gnss"]:
            out.append(("gnss", self._gnss(t)))
        if due["compass"]:
            out.append(("compass", self._compass()))
        if due["imu"]:
            out.append(("imu", self._imu()))
        if due["sonar"]:
            for name in SONARS:
                out.append((name, self._sonar(name, t)))
        result = []
        for dev, lines in out:
            cnt = self.counters.devices[dev]
            if not self.present[dev]:
                cnt.suppressed += len(lines)
                continue
            if not lines:
                continue
            if self._faulty and self._fault_on[dev]:
                lines = self._inject(dev, lines)
            cnt.sentences += len(lines)
            if self.cfg.tag_times:
                tag = tag_block(time=t)
                lines = [tag + line for line in lines]
            result.append((dev, "".join(lines).encode("ascii")))
        return result

    def _update_presence(self, t: float) -> None:
        for d in DEVICES:
            self.present[d] = True
        for d, t1, t2 in self.dropouts:
            if t1 <= t < t2:
                self.present[d] = False

    def _drain(self, dt: float) -> None:
        tp, ts = self.sim.thrust
        _, _, psi, u, v, _ = self.sim.state
        cx, cy = self.sim.environment.current_tuple(self.sim.t)
        ur = u - (math.cos(psi) * cx + math.sin(psi) * cy)
        self.battery.step(tp, ts, ur, dt)

    def _inject(self, dev: str, lines: list[str]) -> list[str]:
        rng = self._fault_rng[dev]
        cnt = self.counters.devices[dev]
        out = []
        for line in lines:
            r1, r2 = rng.random(2)
            if r1 < self.cfg.truncate_rate:
                line = nm.truncate(line, rng)
                cnt.truncated += 1
            elif r2 < self.cfg.corrupt_rate:
                line = nm.corrupt(line, rng)
                cnt.corrupted += 1
            out.append(line)
        return out

    # ------------------------------------------------------------------ devices
    def _gnss(self, t: float) -> list[str]:
        c = self.cfg
        de, dn, du, dve, dvn = self.gnss_error.sample(self.every["gnss"] * self.dt)
        utc = self.utc(t)
        if self.in_outage(t):
            self.counters.outage_epochs += 1
            if c.gnss_outage_mode == "silent":
                self.counters.devices["gnss"].suppressed += 1
                return []
            return [nm.gga_nofix(utc), nm.rmc_nofix(utc), nm.vtg_nofix()]
        x, y, psi, u, v, _ = self.sim.state
        lat, lon, alt = self.geodetic(x + de, y + dn, du)
        cs, sn = math.cos(psi), math.sin(psi)
        ve = u * cs - v * sn + dve
        vn = u * sn + v * cs + dvn
        sog = math.hypot(ve, vn)
        cog = math.degrees(math.atan2(ve, vn)) % 360.0
        var = c.magnetic_variation_deg
        sd = self.gnss_error.sigma_axis
        return [
            nm.gga(utc, lat, lon, alt, c.gnss_fix_quality, c.gnss_num_sats, c.gnss_hdop),
            nm.rmc(utc, lat, lon, sog, cog, var),
            nm.vtg(cog, var, sog),
            nm.gst(utc, sd, sd, c.gnss_alt_noise),
        ]

    def _compass(self) -> list[str]:
        c = self.cfg
        w = self._noise["compass"].standard_normal()
        heading = nm.enu_yaw_to_heading_deg(self.sim.state[2]) + c.compass_bias_deg
        heading += c.compass_noise_deg * w
        heading %= 360.0
        return [
            nm.hdt(heading),
            nm.hdg(heading - c.magnetic_variation_deg, c.magnetic_variation_deg),
        ]

    def _imu(self) -> list[str]:
        c = self.cfg
        w = self._noise["imu"].standard_normal(12)
        s = self.sim.state
        yaw, pitch, roll, mag, acc, gyr = imu_truth(
            s, self.sim.derivative(), c.mag_horizontal, c.mag_down, c.magnetic_variation_deg
        )
        yaw = (yaw + c.imu_yaw_noise_deg * w[0]) % 360.0
        pitch += c.imu_tilt_noise_deg * w[1]
        roll += c.imu_tilt_noise_deg * w[2]
        mn = c.imu_mag_noise
        mag = (mag[0] + mn * w[3], mag[1] + mn * w[4], mag[2] + mn * w[5])
        an = c.imu_accel_noise
        acc = (acc[0] + an * w[6], acc[1] + an * w[7], acc[2] + an * w[8])
        gn = c.imu_gyro_noise
        gyr = (gyr[0] + gn * w[9], gyr[1] + gn * w[10], gyr[2] - c.imu_gyro_bias_z + gn * w[11])
        return [nm.vnymr(yaw, pitch, roll, mag, acc, gyr)]

    def _sonar(self, name: str, t: float) -> list[str]:
        c = self.cfg
        w = self._noise[name].standard_normal()
        # the ping left ``latency`` s ago: the pose then, back along the track
        x, y, psi, u, v, r = self.sim.state
        lag = self._sounder.latency
        cs, sn = math.cos(psi), math.sin(psi)
        x, y, psi = x - (u * cs - v * sn) * lag, y - (u * sn + v * cs) * lag, psi - r * lag
        e, n = sonar_position(x, y, psi, self._offsets[name])
        below, what, _, _ = sounder.ping(
            self.seabed.depth, e, n, c.sonar_transducer_depth, self._sounder, w,
            self._gross_rng[name],
        )  # fmt: skip
        ev = self.counters.sonar_events.setdefault(name, {})
        ev[what] = ev.get(what, 0) + 1
        off = c.sonar_transducer_depth
        if 0.0 < below <= c.sonar_max_range:
            lines = [nm.dbt(below), nm.dpt(below, off, c.sonar_max_range)]
        else:
            lines = [nm.dbt_nodepth(), nm.dpt_nodepth(off, c.sonar_max_range)]
        if name == "sonar_center":
            lines.append(nm.mtw(self.sim.environment.water_temperature(t)))
        return lines
