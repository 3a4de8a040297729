"""Parameters of sim_hull_node as a frozen dataclass (pure; no rclpy import).

Declared once by the node with ``morvarid_common.config.declare_config``; the pure
engine (``engine.SimEngine``) and the tests build it directly. Angles given in degrees
are human-facing settings and say so in their names (``*_deg``); everything else is SI.

The fault windows are YAML strings (``"[[30, 60], [120, 130]]"``), not ROS arrays: a
ROS parameter array cannot be nested, and an empty-list default would be declared as a
byte array by rclpy (so it could not be overridden with numbers). Quote them so ROS
reads a string: in a parameter file ``gnss_outages: "[[30, 60]]"``, on the command line
``-p 'gnss_outages:="[[30, 60]]"'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import yaml
from morvarid_common import contract
from morvarid_common.config import param
from morvarid_model.params import resolve_hull

from .obstacle_sensors import LidarParams, UltrasonicParams

DEVICES = ("gnss", "compass", "imu", "sonar_port", "sonar_center", "sonar_stbd")
SONARS = ("sonar_port", "sonar_center", "sonar_stbd")


def _parse_yaml_list(text: str, name: str) -> list:
    if not text.strip():
        return []
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"{name}: not valid YAML: {exc}") from exc
    if value is None:
        return []
    if not isinstance(value, list):
        raise ValueError(f"{name}: expected a list, got {value!r}")
    return value


def parse_windows(text: str, name: str = "gnss_outages") -> list[tuple[float, float]]:
    """``"[[t1, t2], ...]"`` -> [(t1, t2), ...] in sim seconds, each t1 < t2."""
    out = []
    for item in _parse_yaml_list(text, name):
        if not (isinstance(item, list | tuple) and len(item) == 2):
            raise ValueError(f"{name}: each window must be [start, end], got {item!r}")
        t1, t2 = (float(v) for v in item)
        if not (math.isfinite(t1) and math.isfinite(t2) and t1 < t2):
            raise ValueError(f"{name}: window needs start < end, got {item!r}")
        out.append((t1, t2))
    return out


def parse_dropouts(text: str) -> list[tuple[str, float, float]]:
    """``"[[gnss, 10, 20], ...]"`` -> [(device, t_gone, t_back), ...]; t_back < 0: never."""
    out = []
    for item in _parse_yaml_list(text, "device_dropouts"):
        if not (isinstance(item, list | tuple) and len(item) == 3):
            raise ValueError(f"device_dropouts: each entry is [device, t1, t2], got {item!r}")
        dev, t1, t2 = str(item[0]), float(item[1]), float(item[2])
        if dev not in DEVICES:
            raise ValueError(f"device_dropouts: unknown device {dev!r} (known: {DEVICES})")
        if t2 < 0:
            t2 = math.inf
        if not t1 < t2:
            raise ValueError(f"device_dropouts: need t1 < t2, got {item!r}")
        out.append((dev, t1, t2))
    return out


def parse_mounts(text: str, name: str = "ultrasonic_mounts") -> list[tuple[float, ...]]:
    """``"[[x, y, z, yaw_deg], ...]"`` -> [(x, y, yaw rad), ...] in base_link."""
    out = []
    for item in _parse_yaml_list(text, name):
        if not (isinstance(item, list | tuple) and len(item) == 4):
            raise ValueError(f"{name}: each mount is [x, y, z, yaw_deg], got {item!r}")
        x, y, _, yaw = (float(v) for v in item)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f"{name}: need finite values, got {item!r}")
        out.append((x, y, math.radians(yaw)))
    return out


def parse_bumps(text: str) -> tuple[tuple[float, float, float, float], ...]:
    """``"[[east, north, height, sigma], ...]"`` -> the seabed's Gaussian bumps."""
    out = []
    for item in _parse_yaml_list(text, "seabed_bumps"):
        if not (isinstance(item, list | tuple) and len(item) == 4):
            raise ValueError(f"seabed_bumps: each is [east, north, height, sigma], got {item!r}")
        e, n, h, sg = (float(v) for v in item)
        if not (all(math.isfinite(v) for v in (e, n, h)) and sg > 0):
            raise ValueError(f"seabed_bumps: need finite values and sigma > 0, got {item!r}")
        out.append((e, n, h, sg))
    return tuple(out)


@dataclass(frozen=True)
class SimConfig:
    # integration and time
    dt: float = param(0.01, "fixed integration step, s (100 Hz)")
    speedup: float = param(1.0, "sim seconds per wall second; 0 = as fast as possible")
    start_epoch: float = param(
        1529049600.0, "UTC (s since 1970) of sim time 0 in NMEA sentences (2018-06-15 08:00)"
    )
    cmd_timeout: float = param(1.0, "thrust commands older than this (sim s) count as zero")
    tag_times: bool = param(
        False,
        "prefix every sentence with an NMEA 4.10 TAG block whose c: is its sim (ROS) time, "
        "so drivers with stamp_source: tag stamp a sample with its own time at any load",
    )
    ground_truth_rate: float = param(50.0, "sim/ground_truth rate, Hz of sim time")
    clock_rate: float = param(100.0, "clock rate with use_sim_time, Hz of sim time")
    battery_rate: float = param(1.0, "battery message rate, Hz of sim time")
    lockstep: bool = param(
        True, "with sim time, step only as fast as the control chain answers (lockstep.py)"
    )
    lockstep_lead: float = param(
        0.0, "lockstep: sim s allowed past the newest guidance answer (0 = off: fixes only)"
    )
    lockstep_fix_lead: float = param(0.01, "lockstep: sim s allowed past an unanswered fix")
    lockstep_imu_lead: float = param(
        0.02, "lockstep: sim s allowed past an IMU sample not yet back as imu/data (0 = off)"
    )
    lockstep_odometry_rate: float = param(
        0.0,
        "lockstep: the EKF's odometry rate with odometry_trigger imu (0 = off); the IMU "
        "sample opening each 1/rate slot is held like a fix until its thrust answer "
        "(needs tag_times and the drivers' stamp_source tag)",
    )
    lockstep_compass_lead: float = param(
        -1.0, "lockstep: sim s allowed past a heading not yet back as compass/heading (< 0 off)"
    )
    stagger_devices: bool = param(
        False,
        "write GNSS, compass and sonar one step after the IMU's phase, so that no other "
        "sensor shares a step with an IMU sample (with the lockstep's gates the EKF then "
        "takes every sample in stamp order at any load)",
    )
    lockstep_timeout: float = param(0.5, "lockstep: wall s a hold lasts before it is let go")
    # where the devices appear
    run_dir: str = param("", "run directory; '' = $MORVARID_RUN_DIR or a fresh temp dir")
    device_symlinks: bool = param(True, "make run_dir/dev/<name> symlinks to the pty slaves")
    # datum and initial state
    datum_lat: float = param(contract.DEFAULT_DATUM[0], "map origin latitude, deg")
    datum_lon: float = param(contract.DEFAULT_DATUM[1], "map origin longitude, deg")
    datum_alt: float = param(contract.DEFAULT_DATUM[2], "map origin ellipsoidal height, m")
    x0: list[float] = param([0.0, 0.0], "initial position [east, north] in map, m")
    yaw0: float = param(0.0, "initial yaw, rad ENU (0 = East, CCW +)")
    u0: float = param(0.0, "initial surge speed, m/s")
    # hull and thrusters
    hull: str = param(
        "morvarid", "hull parameter set (morvarid, morvarid_coupled, ...) or a hull.yaml file"
    )
    thruster_max: float = param(150.0, "max forward thrust per side, N (400 for new motors)")
    thruster_reverse_ratio: float = param(0.5, "max reverse thrust / max forward thrust")
    thruster_time_constant: float = param(0.3, "first-order thrust lag, s")
    thruster_deadband: float = param(0.0, "commands below this |N| give no thrust")
    thruster_misalignment_deg: float = param(0.0, "thrust line yaw, deg (+ CCW)")
    thruster_gain_port: float = param(1.0, "port thrust gain error (1 = exact)")
    thruster_gain_stbd: float = param(1.0, "starboard thrust gain error (1 = exact)")
    # environment
    current_east: float = param(0.0, "water current East, m/s")
    current_north: float = param(0.0, "water current North, m/s")
    current_var_amplitude: float = param(0.0, "slow current variation per axis, m/s")
    current_var_period: float = param(1800.0, "period of the current variation, s")
    gust_force: float = param(0.0, "wind gust force bound (surge and sway), N")
    gust_moment: float = param(0.0, "wind gust yaw moment bound, N m")
    wave_force: float = param(0.0, "wave force bound (surge and sway), N")
    wave_moment: float = param(0.0, "wave yaw moment bound, N m")
    env_seed: int = param(0, "seed of the disturbance and current phases")
    water_temp: float = param(20.0, "water temperature, deg C")
    water_temp_amplitude: float = param(0.0, "water temperature daily variation, deg C")
    # seabed
    seabed_file: str = param("", ".npy or .csv depth grid (rows North, cols East); '' = shelf")
    seabed_east0: float = param(0.0, "East of the grid's first column, m")
    seabed_north0: float = param(0.0, "North of the grid's first row, m")
    seabed_spacing: float = param(1.0, "grid spacing, m")
    seabed_depth0: float = param(6.0, "default shelf: depth at the map origin, m")
    seabed_slope_north: float = param(0.02, "default shelf: depth gain per m North")
    seabed_relief: float = param(0.6, "default shelf: relief amplitude, m")
    seabed_seed: int = param(1, "default shelf: relief seed")
    seabed_bumps: str = param(
        "[[60.0, 12.0, 0.8, 6.0], [110.0, 38.0, -0.6, 10.0]]",
        "default shelf: features of known size, YAML '[[east, north, height, sigma], ...]' "
        "Gaussian bumps (height m, + shoaler; sigma m); '' = none",
    )
    # battery
    battery_capacity_wh: float = param(8000.0, "pack energy, Wh")
    battery_initial_soc: float = param(1.0, "initial state of charge, 0..1")
    battery_hotel_power: float = param(60.0, "electronics load, W")
    battery_charge_power: float = param(0.0, "solar charging, W")
    # sensors
    noise_seed: int = param(1, "seed of all sensor noise")
    gnss_rate: float = param(5.0, "GGA/RMC/VTG/GST rate, Hz")
    gnss_noise: float = param(0.7, "GNSS white position noise per horizontal axis, m")
    gnss_bias_sigma: float = param(0.2, "GNSS Gauss-Markov bias sigma per axis, m")
    gnss_bias_tau: float = param(600.0, "GNSS bias time constant, s")
    gnss_alt_noise: float = param(1.5, "GNSS height noise, m")
    gnss_vel_noise: float = param(0.05, "GNSS velocity noise per axis, m/s")
    gnss_num_sats: int = param(10, "satellites in GGA")
    gnss_hdop: float = param(0.9, "HDOP in GGA")
    gnss_fix_quality: int = param(1, "GGA fix quality when fixed (1 GPS, 2 DGPS, 4 RTK)")
    compass_rate: float = param(10.0, "HDT/HDG rate, Hz")
    compass_noise_deg: float = param(0.5, "compass heading noise, deg")
    compass_bias_deg: float = param(
        0.0, "constant compass heading error (uncorrected deviation), deg, clockwise + (HDT, HDG)"
    )
    magnetic_variation_deg: float = param(5.3, "magnetic variation, deg (+ East)")
    imu_rate: float = param(50.0, "$VNYMR rate, Hz")
    imu_yaw_noise_deg: float = param(0.5, "IMU yaw noise, deg")
    imu_tilt_noise_deg: float = param(0.1, "IMU pitch/roll noise, deg")
    imu_gyro_noise: float = param(0.002, "IMU gyro noise, rad/s")
    imu_gyro_bias_z: float = param(0.0, "IMU constant z gyro bias (FLU), rad/s")
    imu_accel_noise: float = param(0.05, "IMU accelerometer noise, m/s^2")
    imu_mag_noise: float = param(0.002, "IMU magnetometer noise, gauss")
    mag_horizontal: float = param(0.27, "Earth field horizontal intensity, gauss")
    mag_down: float = param(0.385, "Earth field down component, gauss")
    sonar_rate: float = param(5.0, "DBT/DPT (and MTW) rate, Hz")
    sonar_port_xy: list[float] = param([0.0, 0.6], "port sounder [x fwd, y left] in body, m")
    sonar_center_xy: list[float] = param([0.0, 0.0], "center sounder [x, y] in body, m")
    sonar_stbd_xy: list[float] = param([0.0, -0.6], "starboard sounder [x, y] in body, m")
    sonar_transducer_depth: float = param(0.3, "transducer depth below the surface, m")
    sonar_noise: float = param(0.03, "sounding noise a, m (sigma sqrt(a^2 + (b d)^2))")
    # the SIMULATED sounder error model (morvarid_model.sounder): plausible defaults
    sonar_noise_b: float = param(0.001, "sounding noise b, per m of depth")
    sonar_latency: float = param(0.05, "sounder latency: the ping is this much older, s")
    sonar_beam_width_deg: float = param(
        8.0, "beam width, deg: the shallowest return in the cone (0 = on the axis)"
    )
    sonar_spike_rate: float = param(0.003, "share of pings with a 0.5-3 m spike")
    sonar_double_echo_rate: float = param(0.002, "share of pings giving the second echo")
    sonar_dropout_rate: float = param(0.005, "share of pings with no bottom")
    sonar_max_range: float = param(100.0, "sounder range scale; deeper gives no depth, m")
    # obstacles and the obstacle sensors (obstacle_sensors.py; docs/design/obstacles.md)
    obstacles_file: str = param(
        "",
        "obstacle file (YAML circles and polygons): the simulated lidar and ultrasonic "
        "ring publish when given, seeing them and the shore; '' = neither sensor",
    )
    hull_draft: float = param(0.3, "hull draft, m: the shore is where the seabed is at or above it")
    lidar_frame: str = param("lidar_link", "simulated lidar's frame (the vessel file's lidar)")
    lidar_mount: list[float] = param(
        [0.5, 0.0, 1.2, 0.0], "simulated lidar's mount [x, y, z, yaw_deg] in base_link"
    )
    ultrasonic_mounts: str = param(
        "[[1.5, 0.0, 0.3, 0.0], [1.3, -0.9, 0.3, -45.0], [0.0, -1.0, 0.3, -90.0], "
        "[-1.3, -0.9, 0.3, -135.0], [-1.5, 0.0, 0.3, 180.0], [-1.3, 0.9, 0.3, 135.0], "
        "[0.0, 1.0, 0.3, 90.0], [1.3, 0.9, 0.3, 45.0]]",
        "simulated ultrasonic ring, YAML '[[x, y, z, yaw_deg], ...]' in base_link, 0 = bow "
        "then clockwise (frames ultrasonic_<i>_link; the vessel file's ultrasonic.mounts)",
    )
    lidar_rate: float = param(10.0, "simulated lidar scans per second, Hz of sim time")
    lidar_beams: int = param(360, "simulated lidar beams over 360 deg")
    lidar_range_max: float = param(30.0, "simulated lidar range, m")
    lidar_noise: float = param(0.03, "simulated lidar range noise, 1 sigma, m")
    lidar_dropout_rate: float = param(0.02, "share of simulated lidar beams with no return")
    lidar_spurious_rate: float = param(
        0.002, "share of simulated lidar beams with a return at a random range (spray)"
    )
    ultrasonic_rate: float = param(10.0, "simulated ultrasonic ring rate, Hz of sim time")
    ultrasonic_range_max: float = param(5.0, "simulated ultrasonic range, m")
    ultrasonic_fov_deg: float = param(30.0, "simulated ultrasonic cone, full angle, deg")
    ultrasonic_noise: float = param(0.02, "simulated ultrasonic range noise, m")
    ultrasonic_dropout_rate: float = param(0.02, "share of simulated echoes missed")
    # faults
    gnss_outages: str = param("", "GNSS outage windows, YAML '[[t1, t2], ...]' sim s")
    gnss_outage_mode: str = param("silent", "'silent' (no GNSS sentences) or 'nofix'")
    corrupt_rate: float = param(0.0, "probability a sentence has a wrong character")
    truncate_rate: float = param(0.0, "probability a sentence is cut short")
    fault_devices: list[str] = param(["all"], "devices the corrupt/truncate faults hit")
    fault_seed: int = param(7, "seed of the corrupt/truncate faults")
    device_dropouts: str = param("", "YAML '[[device, t_gone, t_back], ...]'; t_back<0 never")
    # the motor board (board.py; docs/motor_board.md)
    thrust_source: str = param(
        "topics",
        "'topics': thrust from thrusters/{port,stbd}/thrust (other simulators' way); "
        "'board': a simulated motor board on the pty dev/board (motor_board_node's PWM)",
    )
    board_watchdog: float = param(0.5, "simulated board: s without a thrust frame -> neutral")
    board_calibration_port: str = param("", "simulated board: port thruster curve; '' = default")
    board_calibration_stbd: str = param("", "simulated board: stbd thruster curve; '' = default")
    board_reverse_port: bool = param(False, "simulated board: port thruster wired reversed")
    board_reverse_stbd: bool = param(False, "simulated board: stbd thruster wired reversed")

    def validate(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be > 0, got {self.dt}")
        if not (self.speedup >= 0 and math.isfinite(self.speedup)):
            raise ValueError(f"speedup must be >= 0 (0 = as fast as possible), got {self.speedup}")
        resolve_hull(self.hull)  # a named hull or a hull .yaml file (ValueError if neither)
        if len(self.x0) != 2:
            raise ValueError(f"x0 must be [east, north], got {self.x0}")
        for name in ("sonar_port_xy", "sonar_center_xy", "sonar_stbd_xy"):
            if len(getattr(self, name)) != 2:
                raise ValueError(f"{name} must be [x, y], got {getattr(self, name)}")
        for name in (
            "ground_truth_rate",
            "clock_rate",
            "battery_rate",
            "gnss_rate",
            "compass_rate",
            "imu_rate",
            "sonar_rate",
            "lidar_rate",
            "ultrasonic_rate",
        ):
            rate = getattr(self, name)
            if not rate > 0:
                raise ValueError(f"{name} must be > 0, got {rate}")
            if rate * self.dt > 1.0 + 1e-9:
                raise ValueError(f"{name} {rate} Hz is faster than the step 1/dt")
        for name in (
            "gnss_noise",
            "gnss_bias_sigma",
            "gnss_alt_noise",
            "gnss_vel_noise",
            "compass_noise_deg",
            "imu_yaw_noise_deg",
            "imu_tilt_noise_deg",
            "imu_gyro_noise",
            "imu_accel_noise",
            "imu_mag_noise",
            "sonar_noise",
            "sonar_noise_b",
            "sonar_latency",
            "cmd_timeout",
        ):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0")
        if not (math.isfinite(self.compass_bias_deg) and abs(self.compass_bias_deg) <= 180.0):
            raise ValueError(f"compass_bias_deg must be within +-180, got {self.compass_bias_deg}")
        if not self.gnss_bias_tau > 0:
            raise ValueError("gnss_bias_tau must be > 0")
        for name in ("corrupt_rate", "truncate_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1]")
        if self.gnss_outage_mode not in ("silent", "nofix"):
            raise ValueError("gnss_outage_mode must be 'silent' or 'nofix'")
        for dev in self.fault_devices:
            if dev != "all" and dev not in DEVICES:
                raise ValueError(f"fault_devices: unknown device {dev!r}")
        if self.thrust_source not in ("topics", "board"):
            raise ValueError(
                f"thrust_source must be 'topics' or 'board', got {self.thrust_source!r}"
            )
        if not (math.isfinite(self.board_watchdog) and self.board_watchdog > 0):
            raise ValueError(f"board_watchdog must be > 0, got {self.board_watchdog}")
        if not (
            self.lockstep_lead >= 0
            and self.lockstep_fix_lead >= 0
            and self.lockstep_imu_lead >= 0
            and self.lockstep_odometry_rate >= 0
        ):
            raise ValueError(
                "lockstep_lead, lockstep_fix_lead, lockstep_imu_lead and "
                "lockstep_odometry_rate must be >= 0"
            )
        if not self.lockstep_timeout > 0:
            raise ValueError("lockstep_timeout must be > 0")
        parse_windows(self.gnss_outages)
        parse_dropouts(self.device_dropouts)
        self.sounder_errors().validate()
        parse_bumps(self.seabed_bumps)
        lidar_params(self).validate()
        ultrasonic_params(self).validate()
        if len(self.lidar_mount) != 4:
            raise ValueError(f"lidar_mount must be [x, y, z, yaw_deg], got {self.lidar_mount}")
        if len(parse_mounts(self.ultrasonic_mounts)) > contract.ULTRASONIC_COUNT:
            raise ValueError(f"ultrasonic_mounts: at most {contract.ULTRASONIC_COUNT} sensors")
        if not self.hull_draft >= 0:
            raise ValueError(f"hull_draft must be >= 0, got {self.hull_draft}")

    def sounder_errors(self):
        from morvarid_model.sounder import SounderErrors

        return SounderErrors(
            sigma_a=self.sonar_noise, sigma_b=self.sonar_noise_b, latency=self.sonar_latency,
            beam_width_deg=self.sonar_beam_width_deg, spike_rate=self.sonar_spike_rate,
            double_echo_rate=self.sonar_double_echo_rate, dropout_rate=self.sonar_dropout_rate,
        )  # fmt: skip

    def every(self, rate: float) -> int:
        """Steps between outputs at ``rate`` Hz (rounded to whole steps, at least 1)."""
        return max(1, round(1.0 / (rate * self.dt)))


def lidar_params(cfg: SimConfig) -> LidarParams:
    """The simulated lidar's parameters from a ``SimConfig``."""
    return LidarParams(
        rate=cfg.lidar_rate, beams=cfg.lidar_beams, range_max=cfg.lidar_range_max,
        noise=cfg.lidar_noise, dropout_rate=cfg.lidar_dropout_rate,
        spurious_rate=cfg.lidar_spurious_rate,
    )  # fmt: skip


def ultrasonic_params(cfg: SimConfig) -> UltrasonicParams:
    """The simulated ultrasonic ring's parameters from a ``SimConfig``."""
    return UltrasonicParams(
        range_max=cfg.ultrasonic_range_max, field_of_view_deg=cfg.ultrasonic_fov_deg,
        noise=cfg.ultrasonic_noise, dropout_rate=cfg.ultrasonic_dropout_rate,
    )  # fmt: skip
