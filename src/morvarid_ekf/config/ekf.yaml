# Parameters of ekf_node (morvarid_ekf/config.py documents each one).
# The defaults below equal the dataclass defaults; the process-noise values are the
# calibration described in config.py's docstring.
ekf:
  ros__parameters:
    rate: 20.0  # Hz at which odometry/filtered is published
    datum_lat: 36.856451  # map origin latitude, deg (paper's Caspian start)
    datum_lon: 53.369  # map origin longitude, deg
    datum_alt: 0.0  # map origin ellipsoidal altitude, m
    map_frame: "map"  # frame of the published pose
    base_frame: "base_link"  # child frame of the published odometry (twist frame)
    use_message_covariance: true  # use the covariance a sensor message carries when it is filled in
    max_future_s: 2.0  # reject messages stamped more than this ahead of the clock
    diagnostics_period: 1.0  # s between diagnostics messages
    hull: "morvarid"  # hull parameter set (morvarid_model.params.HULLS) or a hull.yaml file
    thruster_max: 150.0  # max forward thrust per side, N (sim default 150)
    thruster_reverse_ratio: 0.5  # reverse thrust limit as a fraction of max
    thruster_time_constant: 0.3  # first-order thrust lag, s
    thruster_deadband: 0.0  # command deadband, N
    thruster_misalignment: 0.0  # thrust line yaw, rad (+ CCW)
    max_predict_dt: 0.05  # longest Euler sub-step of the prediction, s
    water_current: true  # augment the state with the ENU water current
    thrust_bias: true  # augment with thrust-line bias states per N of total thrust: surge gain error, side force (misalignment) and yaw moment arm (unequal thrusters)
    disturbance_states: true  # augment with Gauss-Markov body accelerations for the unmodelled tau_w
    gnss_bias_mode: "estimate"  # GNSS Gauss-Markov bias: estimate (augmented states), consider (Schmidt consider states) or white (folded into R: overconfident, for comparison)
    use_accelerometer: true  # use the IMU accelerations (else yaw rate only)
    stacked_h_paper: false  # paper eq 9: one stacked update z=[x,y,psi,u/T,v/T,r] at each GNSS fix with H=diag(1,1,1,1/T,1/T,1) instead of one update per sensor
    stacked_t: 0.2  # T of the stacked H option, s (the paper's filter step)
    gnss_white_sigma: 0.7  # GNSS white position noise per axis, m
    gnss_bias_sigma: 0.2  # GNSS Gauss-Markov bias sigma per axis, m
    gnss_bias_tau: 600.0  # GNSS bias time constant, s
    gnss_min_white_fraction: 0.25  # floor of the white part of a message's variance once the bias is taken out
    gnss_vel_sigma: 0.05  # GNSS velocity noise per ENU axis, m/s
    gnss_vel_min_speed: 0.0  # skip GNSS velocity updates below this speed over ground, m/s
    compass_sigma: 0.008726646259971648  # compass heading noise, rad
    gyro_sigma: 0.002  # IMU yaw-rate noise, rad/s
    accel_sigma: 0.05  # IMU horizontal acceleration noise, m/s^2
    q_position: 0.0001  # position random walk, m^2/s
    q_heading: 1.0e-07  # heading random walk, rad^2/s
    q_surge: 1.0e-05  # surge acceleration white noise, (m/s)^2/s
    q_sway: 1.0e-06  # sway acceleration white noise, (m/s)^2/s
    q_yaw_rate: 1.0e-07  # yaw acceleration white noise, (rad/s)^2/s
    disturbance_sigma: [0.0075, 0.0035, 0.0025]  # Gauss-Markov sigma of tau_w/M: surge, sway m/s^2, yaw rad/s^2
    disturbance_tau: [1.0, 1.0, 1.0]  # Gauss-Markov time constants of the disturbance states, s
    q_current: 1.0e-08  # water current random walk, (m/s)^2/s
    q_thrust_bias: [1.0e-08, 1.0e-08, 1.0e-08]  # thrust-line bias random walk: k_u, k_v (1/s), k_r (m^2/s)
    init_position_sigma: 100.0  # prior position sigma before the first fix, m
    init_speed_sigma: 1.0  # initial surge/sway sigma without GNSS velocity, m/s
    init_yaw_rate_sigma: 0.1  # initial yaw-rate sigma without a gyro, rad/s
    init_current_sigma: 0.3  # initial water current sigma per axis, m/s
    init_thrust_bias_sigma: [0.05, 0.05, 0.05]  # initial thrust-line bias sigma: k_u (gain), k_v (sin of the misalignment), k_r (m)
    init_sync_s: 0.5  # heading/velocity older than this is not used to init, s
    init_heading_from_cog: true  # with no compass heading ever received, start from the course over ground once init_cog_samples GNSS courses (gnss/vel, or fixes init_cog_distance apart) at init_cog_min_speed or more agree within init_cog_spread_deg
    init_cog_min_speed: 0.5  # speed over ground for a course to count, m/s
    init_cog_distance: 5.0  # fixes at least this far apart give a course, m
    init_cog_samples: 3  # agreeing courses needed to start from the course
    init_cog_spread_deg: 20.0  # largest course difference from their mean, deg
    init_cog_window_s: 10.0  # courses older than this are not used, s
    init_cog_sigma_deg: 30.0  # heading sigma of a start from the course (drift, leeway, current), deg
    cog_heading_sigma_deg: 10.0  # after a start from the course, while no compass heading ever came: each GNSS velocity at init_cog_min_speed or more also updates the heading with its course at this sigma, deg (0 = only the start)
    gate_gnss: 13.82  # chi-square gate of GNSS position (2 dof)
    gate_gnss_vel: 13.82  # chi-square gate of GNSS velocity (2 dof)
    gate_compass: 10.83  # chi-square gate of compass heading (1 dof)
    gate_imu: 16.27  # chi-square gate of the IMU (3 dof; 10.83 yaw rate only)
    gate_stacked: 22.46  # chi-square gate of the stacked update (6 dof)
    gnss_reinit_after: 10  # consecutive rejected fixes after which the position is re-initialised
    compass_reinit_after: 20  # consecutive rejected headings after which the heading is re-initialised
    history_s: 1.0  # out-of-order buffer: older messages are re-filtered, s
    gnss_timeout: 1.0  # s without a fix before GNSS is reported stale
    gnss_vel_timeout: 1.0  # s without GNSS velocity before it is stale
    compass_timeout: 0.5  # s without a heading before the compass is stale
    imu_timeout: 0.2  # s without IMU data before it is stale
    thrust_timeout: 1.0  # s without a thrust command before the thrusters are taken as stopped
    pd_min_eig: 1.0e-12  # eigenvalue floor when P has to be repaired
    compiled: true  # covariance algebra compiled with numba (kernels.py); false: the numpy path
