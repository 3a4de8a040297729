"""Parameters of the EKF and of ``ekf_node`` as one frozen dataclass (no rclpy import).

``ekf_node`` declares every field as a ROS parameter (``morvarid_common.config``); the
pure filter (``filter.HullEkf``, ``estimator.Estimator``) reads the same object, so tests
build it directly: ``EkfConfig(water_current=True)``.

Design notes: ``docs/design/ekf.md``, section ``morvarid_ekf.config``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common import contract
from morvarid_common.config import param

GNSS_BIAS_MODES = ("estimate", "consider", "white")


@dataclass(frozen=True)
class EkfConfig:
    """Everything the EKF and its node can be told (see the module docstring)."""

    # ---------------------------------------------------------------- node
    rate: float = param(20.0, "Hz at which odometry/filtered is published")
    datum_lat: float = param(
        contract.DEFAULT_DATUM[0], "map origin latitude, deg (paper's Caspian start)"
    )
    datum_lon: float = param(contract.DEFAULT_DATUM[1], "map origin longitude, deg")
    datum_alt: float = param(contract.DEFAULT_DATUM[2], "map origin ellipsoidal altitude, m")
    map_frame: str = param(contract.MAP_FRAME, "frame of the published pose")
    base_frame: str = param(
        contract.BASE_FRAME, "child frame of the published odometry (twist frame)"
    )
    use_message_covariance: bool = param(
        True, "use the covariance a sensor message carries when it is filled in"
    )
    max_future_s: float = param(2.0, "reject messages stamped more than this ahead of the clock")
    diagnostics_period: float = param(1.0, "s between diagnostics messages")
    # ---------------------------------------------------------------- model
    hull: str = param(
        "morvarid", "hull parameter set (morvarid_model.params.HULLS) or a hull.yaml file"
    )
    thruster_max: float = param(150.0, "max forward thrust per side, N (sim default 150)")
    thruster_reverse_ratio: float = param(0.5, "reverse thrust limit as a fraction of max")
    thruster_time_constant: float = param(0.3, "first-order thrust lag, s")
    thruster_deadband: float = param(0.0, "command deadband, N")
    thruster_misalignment: float = param(0.0, "thrust line yaw, rad (+ CCW)")
    max_predict_dt: float = param(0.05, "longest Euler sub-step of the prediction, s")
    # ---------------------------------------------------------------- options
    water_current: bool = param(True, "augment the state with the ENU water current")
    thrust_bias: bool = param(
        True,
        "augment with thrust-line bias states per N of total thrust: surge gain error, "
        "side force (misalignment) and yaw moment arm (unequal thrusters)",
    )
    disturbance_states: bool = param(
        True, "augment with Gauss-Markov body accelerations for the unmodelled tau_w"
    )
    gnss_bias_mode: str = param(
        "estimate",
        "GNSS Gauss-Markov bias: estimate (augmented states), consider (Schmidt "
        "consider states) or white (folded into R: overconfident, for comparison)",
    )
    use_accelerometer: bool = param(True, "use the IMU accelerations (else yaw rate only)")
    stacked_h_paper: bool = param(
        False,
        "paper eq 9: one stacked update z=[x,y,psi,u/T,v/T,r] at each GNSS fix with "
        "H=diag(1,1,1,1/T,1/T,1) instead of one update per sensor",
    )
    stacked_t: float = param(0.2, "T of the stacked H option, s (the paper's filter step)")
    # ---------------------------------------------------------------- sensors
    gnss_white_sigma: float = param(0.7, "GNSS white position noise per axis, m")
    gnss_bias_sigma: float = param(0.2, "GNSS Gauss-Markov bias sigma per axis, m")
    gnss_bias_tau: float = param(600.0, "GNSS bias time constant, s")
    gnss_min_white_fraction: float = param(
        0.25, "floor of the white part of a message's variance once the bias is taken out"
    )
    gnss_vel_sigma: float = param(0.05, "GNSS velocity noise per ENU axis, m/s")
    gnss_vel_min_speed: float = param(
        0.0, "skip GNSS velocity updates below this speed over ground, m/s"
    )
    compass_sigma: float = param(math.radians(0.5), "compass heading noise, rad")
    gyro_sigma: float = param(0.002, "IMU yaw-rate noise, rad/s")
    accel_sigma: float = param(0.05, "IMU horizontal acceleration noise, m/s^2")
    # ---------------------------------------------------------------- process noise
    q_position: float = param(1e-4, "position random walk, m^2/s")
    q_heading: float = param(1e-7, "heading random walk, rad^2/s")
    q_surge: float = param(1e-5, "surge acceleration white noise, (m/s)^2/s")
    q_sway: float = param(1e-6, "sway acceleration white noise, (m/s)^2/s")
    q_yaw_rate: float = param(1e-7, "yaw acceleration white noise, (rad/s)^2/s")
    disturbance_sigma: list[float] = param(
        [0.0075, 0.0035, 0.0025], "Gauss-Markov sigma of tau_w/M: surge, sway m/s^2, yaw rad/s^2"
    )
    disturbance_tau: list[float] = param(
        [1.0, 1.0, 1.0], "Gauss-Markov time constants of the disturbance states, s"
    )
    q_current: float = param(1e-8, "water current random walk, (m/s)^2/s")
    q_thrust_bias: list[float] = param(
        [1e-8, 1e-8, 1e-8], "thrust-line bias random walk: k_u, k_v (1/s), k_r (m^2/s)"
    )
    # ---------------------------------------------------------------- initialisation
    init_position_sigma: float = param(100.0, "prior position sigma before the first fix, m")
    init_speed_sigma: float = param(1.0, "initial surge/sway sigma without GNSS velocity, m/s")
    init_yaw_rate_sigma: float = param(0.1, "initial yaw-rate sigma without a gyro, rad/s")
    init_current_sigma: float = param(0.3, "initial water current sigma per axis, m/s")
    init_thrust_bias_sigma: list[float] = param(
        [0.05, 0.05, 0.05],
        "initial thrust-line bias sigma: k_u (gain), k_v (sin of the misalignment), k_r (m)",
    )
    init_sync_s: float = param(0.5, "heading/velocity older than this is not used to init, s")
    init_heading_from_cog: bool = param(
        True,
        "with no compass heading ever received, start from the course over ground once "
        "init_cog_samples GNSS courses (gnss/vel, or fixes init_cog_distance apart) at "
        "init_cog_min_speed or more agree within init_cog_spread_deg",
    )
    init_cog_min_speed: float = param(0.5, "speed over ground for a course to count, m/s")
    init_cog_distance: float = param(5.0, "fixes at least this far apart give a course, m")
    init_cog_samples: int = param(3, "agreeing courses needed to start from the course")
    init_cog_spread_deg: float = param(20.0, "largest course difference from their mean, deg")
    init_cog_window_s: float = param(10.0, "courses older than this are not used, s")
    init_cog_sigma_deg: float = param(
        30.0, "heading sigma of a start from the course (drift, leeway, current), deg"
    )
    cog_heading_sigma_deg: float = param(
        10.0,
        "after a start from the course, while no compass heading ever came: each GNSS "
        "velocity at init_cog_min_speed or more also updates the heading with its course "
        "at this sigma, deg (0 = only the start)",
    )
    # ---------------------------------------------------------------- gating
    gate_gnss: float = param(13.82, "chi-square gate of GNSS position (2 dof)")
    gate_gnss_vel: float = param(13.82, "chi-square gate of GNSS velocity (2 dof)")
    gate_compass: float = param(10.83, "chi-square gate of compass heading (1 dof)")
    gate_imu: float = param(16.27, "chi-square gate of the IMU (3 dof; 10.83 yaw rate only)")
    gate_stacked: float = param(22.46, "chi-square gate of the stacked update (6 dof)")
    gnss_reinit_after: int = param(
        10, "consecutive rejected fixes after which the position is re-initialised"
    )
    compass_reinit_after: int = param(
        20, "consecutive rejected headings after which the heading is re-initialised"
    )
    # ---------------------------------------------------------------- time
    history_s: float = param(1.0, "out-of-order buffer: older messages are re-filtered, s")
    gnss_timeout: float = param(1.0, "s without a fix before GNSS is reported stale")
    gnss_vel_timeout: float = param(1.0, "s without GNSS velocity before it is stale")
    compass_timeout: float = param(0.5, "s without a heading before the compass is stale")
    imu_timeout: float = param(0.2, "s without IMU data before it is stale")
    thrust_timeout: float = param(
        1.0, "s without a thrust command before the thrusters are taken as stopped"
    )
    pd_min_eig: float = param(1e-12, "eigenvalue floor when P has to be repaired")
    compiled: bool = param(
        True, "covariance algebra compiled with numba (kernels.py); false: the numpy path"
    )

    def validate(self) -> None:
        from morvarid_model.params import resolve_hull

        positive = (
            "rate",
            "max_predict_dt",
            "stacked_t",
            "gnss_white_sigma",
            "gnss_bias_sigma",
            "gnss_bias_tau",
            "gnss_vel_sigma",
            "compass_sigma",
            "gyro_sigma",
            "accel_sigma",
            "init_position_sigma",
            "init_speed_sigma",
            "init_yaw_rate_sigma",
            "init_current_sigma",
            "init_sync_s",
            "init_cog_min_speed",
            "init_cog_distance",
            "init_cog_spread_deg",
            "init_cog_window_s",
            "init_cog_sigma_deg",
            "gate_gnss",
            "gate_gnss_vel",
            "gate_compass",
            "gate_imu",
            "gate_stacked",
            "history_s",
            "gnss_timeout",
            "gnss_vel_timeout",
            "compass_timeout",
            "imu_timeout",
            "thrust_timeout",
            "thruster_max",
            "pd_min_eig",
            "diagnostics_period",
            "max_future_s",
        )
        for name in positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        nonneg = (
            "q_position",
            "q_heading",
            "q_surge",
            "q_sway",
            "q_yaw_rate",
            "q_current",
            "thruster_time_constant",
            "thruster_deadband",
            "gnss_vel_min_speed",
            "cog_heading_sigma_deg",
        )
        for name in nonneg:
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if not 0.0 <= self.thruster_reverse_ratio <= 1.0:
            raise ValueError("thruster_reverse_ratio must be in [0, 1]")
        if not abs(self.thruster_misalignment) < math.pi / 2:
            raise ValueError("thruster_misalignment must be within +-pi/2")
        if not 0.0 < self.gnss_min_white_fraction <= 1.0:
            raise ValueError("gnss_min_white_fraction must be in (0, 1]")
        if self.gnss_bias_mode not in GNSS_BIAS_MODES:
            raise ValueError(f"gnss_bias_mode must be one of {GNSS_BIAS_MODES}")
        resolve_hull(self.hull)  # a named hull or a hull .yaml file (ValueError if neither)
        for name in ("disturbance_sigma", "disturbance_tau", "init_thrust_bias_sigma"):
            v = list(getattr(self, name))
            if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
                raise ValueError(f"{name} must be 3 finite numbers > 0, got {v}")
        v = list(self.q_thrust_bias)
        if len(v) != 3 or not all(math.isfinite(x) and x >= 0 for x in v):
            raise ValueError(f"q_thrust_bias must be 3 finite numbers >= 0, got {v}")
        for name in ("gnss_reinit_after", "compass_reinit_after", "init_cog_samples"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1")
        if not -90.0 <= self.datum_lat <= 90.0 or not -180.0 <= self.datum_lon <= 180.0:
            raise ValueError("datum_lat/datum_lon out of range")
