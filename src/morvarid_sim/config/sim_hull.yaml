# sim_hull_node parameters (simulated hull and devices; docs/interfaces.md).
# Defaults of morvarid_sim.config.SimConfig; units SI unless the name says _deg.
sim_hull:
  ros__parameters:
    use_sim_time: true
    dt: 0.01  # fixed integration step, s (100 Hz)
    speedup: 1.0  # sim seconds per wall second; 0 = as fast as possible
    start_epoch: 1529049600.0  # UTC (s since 1970) of sim time 0 in NMEA sentences (2018-06-15 08:00)
    cmd_timeout: 1.0  # thrust commands older than this (sim s) count as zero
    ground_truth_rate: 50.0  # sim/ground_truth rate, Hz of sim time
    clock_rate: 100.0  # clock rate with use_sim_time, Hz of sim time
    battery_rate: 1.0  # battery message rate, Hz of sim time
    lockstep: true  # with sim time, step only as fast as the control chain answers (lockstep.py)
    lockstep_lead: 0.0  # lockstep: sim s allowed past the newest guidance answer (0 = off: fixes only)
    lockstep_fix_lead: 0.01  # lockstep: sim s allowed past an unanswered fix
    lockstep_timeout: 0.5  # lockstep: wall s a hold lasts before it is let go
    run_dir: ""  # run directory; '' = $MORVARID_RUN_DIR or a fresh temp dir
    device_symlinks: true  # make run_dir/dev/<name> symlinks to the pty slaves
    datum_lat: 36.856451  # map origin latitude, deg
    datum_lon: 53.369  # map origin longitude, deg
    datum_alt: 0.0  # map origin ellipsoidal height, m
    x0: [0.0, 0.0]  # initial position [east, north] in map, m
    yaw0: 0.0  # initial yaw, rad ENU (0 = East, CCW +)
    u0: 0.0  # initial surge speed, m/s
    hull: "morvarid"  # hull parameter set (morvarid, morvarid_coupled, ...) or a hull.yaml file
    thruster_max: 150.0  # max forward thrust per side, N (400 for new motors)
    thruster_reverse_ratio: 0.5  # max reverse thrust / max forward thrust
    thruster_time_constant: 0.3  # first-order thrust lag, s
    thruster_deadband: 0.0  # commands below this |N| give no thrust
    thruster_misalignment_deg: 0.0  # thrust line yaw, deg (+ CCW)
    thruster_gain_port: 1.0  # port thrust gain error (1 = exact)
    thruster_gain_stbd: 1.0  # starboard thrust gain error (1 = exact)
    current_east: 0.0  # water current East, m/s
    current_north: 0.0  # water current North, m/s
    current_var_amplitude: 0.0  # slow current variation per axis, m/s
    current_var_period: 1800.0  # period of the current variation, s
    gust_force: 0.0  # wind gust force bound (surge and sway), N
    gust_moment: 0.0  # wind gust yaw moment bound, N m
    wave_force: 0.0  # wave force bound (surge and sway), N
    wave_moment: 0.0  # wave yaw moment bound, N m
    env_seed: 0  # seed of the disturbance and current phases
    water_temp: 20.0  # water temperature, deg C
    water_temp_amplitude: 0.0  # water temperature daily variation, deg C
    seabed_file: ""  # .npy or .csv depth grid (rows North, cols East); '' = shelf
    seabed_east0: 0.0  # East of the grid's first column, m
    seabed_north0: 0.0  # North of the grid's first row, m
    seabed_spacing: 1.0  # grid spacing, m
    seabed_depth0: 6.0  # default shelf: depth at the map origin, m
    seabed_slope_north: 0.02  # default shelf: depth gain per m North
    seabed_relief: 0.6  # default shelf: relief amplitude, m
    seabed_seed: 1  # default shelf: relief seed
    seabed_bumps: "[[60.0, 12.0, 0.8, 6.0], [110.0, 38.0, -0.6, 10.0]]"  # default shelf: features of known size, YAML [[east, north, height, sigma], ...] Gaussian bumps (height m, + shoaler; sigma m); "" = none
    battery_capacity_wh: 8000.0  # pack energy, Wh
    battery_initial_soc: 1.0  # initial state of charge, 0..1
    battery_hotel_power: 60.0  # electronics load, W
    battery_charge_power: 0.0  # solar charging, W
    noise_seed: 1  # seed of all sensor noise
    gnss_rate: 5.0  # GGA/RMC/VTG/GST rate, Hz
    gnss_noise: 0.7  # GNSS white position noise per horizontal axis, m
    gnss_bias_sigma: 0.2  # GNSS Gauss-Markov bias sigma per axis, m
    gnss_bias_tau: 600.0  # GNSS bias time constant, s
    gnss_alt_noise: 1.5  # GNSS height noise, m
    gnss_vel_noise: 0.05  # GNSS velocity noise per axis, m/s
    gnss_num_sats: 10  # satellites in GGA
    gnss_hdop: 0.9  # HDOP in GGA
    gnss_fix_quality: 1  # GGA fix quality when fixed (1 GPS, 2 DGPS, 4 RTK)
    compass_rate: 10.0  # HDT/HDG rate, Hz
    compass_noise_deg: 0.5  # compass heading noise, deg
    compass_bias_deg: 0.0  # constant compass heading error (uncorrected deviation), deg, clockwise + (HDT, HDG)
    magnetic_variation_deg: 5.3  # magnetic variation, deg (+ East)
    imu_rate: 50.0  # $VNYMR rate, Hz
    imu_yaw_noise_deg: 0.5  # IMU yaw noise, deg
    imu_tilt_noise_deg: 0.1  # IMU pitch/roll noise, deg
    imu_gyro_noise: 0.002  # IMU gyro noise, rad/s
    imu_gyro_bias_z: 0.0  # IMU constant z gyro bias (FLU), rad/s
    imu_accel_noise: 0.05  # IMU accelerometer noise, m/s^2
    imu_mag_noise: 0.002  # IMU magnetometer noise, gauss
    mag_horizontal: 0.27  # Earth field horizontal intensity, gauss
    mag_down: 0.385  # Earth field down component, gauss
    sonar_rate: 5.0  # DBT/DPT (and MTW) rate, Hz
    sonar_port_xy: [0.0, 0.6]  # port sounder [x fwd, y left] in body, m
    sonar_center_xy: [0.0, 0.0]  # center sounder [x, y] in body, m
    sonar_stbd_xy: [0.0, -0.6]  # starboard sounder [x, y] in body, m
    sonar_transducer_depth: 0.3  # transducer depth below the surface, m
    sonar_noise: 0.03  # sounding noise a, m (sigma sqrt(a^2 + (b d)^2))
    # the SIMULATED sounder error model (morvarid_model.sounder): plausible defaults
    sonar_noise_b: 0.001  # sounding noise b, per m of depth
    sonar_latency: 0.05  # sounder latency: the ping is this much older, s
    sonar_beam_width_deg: 8.0  # beam width, deg: the shallowest return in the cone (0 = on the axis)
    sonar_spike_rate: 0.003  # share of pings with a 0.5-3 m spike
    sonar_double_echo_rate: 0.002  # share of pings giving the second echo
    sonar_dropout_rate: 0.005  # share of pings with no bottom
    sonar_max_range: 100.0  # sounder range scale; deeper gives no depth, m
    # obstacles (docs/design/obstacles.md): with a file the simulated lidar and ultrasonic
    # ring publish (lidar/scan, ultrasonic/range_<i>); mounts as in the vessel file
    obstacles_file: ""  # obstacle file (YAML circles and polygons); "" = neither sensor
    hull_draft: 0.3  # hull draft, m: the shore is where the seabed is at or above it
    lidar_rate: 10.0  # simulated lidar scans per second, Hz of sim time
    lidar_range_max: 30.0  # simulated lidar range, m
    lidar_noise: 0.03  # simulated lidar range noise, 1 sigma, m
    lidar_dropout_rate: 0.02  # share of simulated lidar beams with no return
    lidar_spurious_rate: 0.002  # share of simulated lidar beams with a random return (spray)
    ultrasonic_rate: 10.0  # simulated ultrasonic ring rate, Hz of sim time
    gnss_outages: ""  # GNSS outage windows, YAML '[[t1, t2], ...]' sim s
    gnss_outage_mode: "silent"  # 'silent' (no GNSS sentences) or 'nofix'
    corrupt_rate: 0.0  # probability a sentence has a wrong character
    truncate_rate: 0.0  # probability a sentence is cut short
    fault_devices: ["all"]  # devices the corrupt/truncate faults hit
    fault_seed: 7  # seed of the corrupt/truncate faults
    device_dropouts: ""  # YAML '[[device, t_gone, t_back], ...]'; t_back<0 never
