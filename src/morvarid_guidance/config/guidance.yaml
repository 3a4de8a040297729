# Parameters of guidance_node (morvarid_guidance/guidance.py GuidanceConfig).
# Generated from the config dataclasses' defaults and descriptions.
guidance:
  ros__parameters:
    algorithm: "alos"  # guidance law: search_ball | los | ilos | alos
    rate: 10.0  # Hz, guidance update rate
    hull: "morvarid"  # hull model (morvarid_model.params.HULLS) for feed-forwards
    lookahead: 8.0  # m, LOS/ILOS/ALOS lookahead distance Delta
    ilos_sigma: 0.4  # ILOS integral gain sigma (Borhaug et al. 2008)
    ilos_int_max: 30.0  # m, bound of the ILOS integral state
    alos_gamma: 0.006  # rad/(m s), ALOS adaptation gain gamma (Fossen 2023)
    alos_beta_max_deg: 30.0  # deg, ALOS crab-angle estimate bound
    warm_start: true  # warm-start ILOS/ALOS at each line and in turns
    adapt_max_e: 3.0  # m, ILOS/ALOS adapt only within this cross-track error
    adapt_max_edot: 0.3  # m/s, ILOS/ALOS adapt only while the cross-track rate is below this (not in capture)
    heading_kp: 600.0  # N m/rad, heading PID proportional gain
    heading_ki: 30.0  # N m/(rad s), heading PID integral gain
    heading_kd: 900.0  # N m s/rad, yaw-rate feedback gain
    heading_i_max: 40.0  # N m, heading integral bound
    tau_r_max: 135.0  # N m, yaw moment limit
    model_ff: true  # hull-model feed-forwards (damping, Munk and Coriolis terms)
    speed_kp: 400.0  # N/(m/s), speed proportional gain
    speed_ki: 40.0  # N/m, speed integral gain
    speed_i_max: 60.0  # N, speed integral bound
    tau_u_max: 300.0  # N, surge force limit
    tau_u_min: -150.0  # N, most negative (reverse) surge force
    turn_lat_accel: 0.04  # m/s^2, lateral acceleration in turns (sets turn speed)
    min_speed: 0.3  # m/s, lowest speed the profile asks for on the path
    decel: 0.05  # m/s^2, braking before turns and the end
    end_speed: 0.2  # m/s, speed at the last path point
    sb_radius: 6.0  # m, search ball radius B_r = 2 L
    sb_max_radius: 48.0  # m, largest ball when no point is inside B_r
    sb_max_points: 4  # points the search ball uses (the paper: up to 4)
    sb_k2: 1.0  # eq 12 attractive gradient k2 (cancels in eq 13)
    sb_kz: 1.0  # eq 14 z1 per metre of cross-track error
    sb_kdelta: 1.0  # eq 14 units per degree of |delta - path angle|
    sb_kpsi: 3.0  # eq 14 units per degree of heading error (the printed 3)
    sb_force_unit: 5.0  # N of thrust per side per eq 14 unit
    sb_kr: 2.0  # eq 14 addition: units per deg/s of yaw rate (0 = as printed)
    transit_distance: 15.0  # m, farther than this from the start: transit leg
    transit_run_up: 16.0  # m, the transit joins the first straight this far back
    end_distance: 1.0  # m of remaining path at which the mission is complete
    hold_radius: 1.5  # m, hold: inside this radius stop and keep heading
    hold_gain: 0.2  # 1/s, hold: approach speed per metre outside the radius
    hold_speed_max: 0.4  # m/s, hold: approach speed limit
    hold_reverse_distance: 5.0  # m, hold: a point behind and nearer: reverse
    stop_speed: 0.1  # m/s, speed over ground counted as stopped
    stop_yaw_rate: 0.01  # rad/s, yaw rate counted as stopped (heading settled)
    complete_hold_s: 5.0  # s stopped at the end before the mission is done
    exit_when_complete: false  # exit (code 0) once done (node)
    odom_timeout: 1.0  # s without odometry before zero wrench and ERROR (node)
    current_max_sigma: 0.05  # m/s, use the estimator's water current (feed-forwards, crab warm start) when its sigma per axis is below this (0 = never)
    current_timeout: 2.0  # s without a water current estimate before it is dropped (node)
