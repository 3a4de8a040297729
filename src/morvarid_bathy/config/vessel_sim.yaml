# Vessel configuration of the SIMULATED Morvarid boat (morvarid_sim's geometry), read by
# morvarid_bathy.vessel (its docstring defines every key, frame and sign). It matches
# morvarid_sim/config.py: sonar_port_xy [0, 0.6], sonar_center_xy [0, 0],
# sonar_stbd_xy [0, -0.6], sonar_transducer_depth 0.3, the GNSS fix at the base_link
# origin, and morvarid_drivers/config/sonar.yaml (offsets 0.3: the published depth is
# below the surface). NOT the real boat's survey: measure the lever arms, drafts and
# latencies on the boat and write a file of its own.
vessel:
  name: Morvarid (simulated boat)
  simulated: true
  # base_link: REP 103 (x forward, y left, z up), origin on the centreline at the
  # static waterline
  waterline_z: 0.0
  # odometry/filtered is the GNSS antenna's position (the EKF applies no lever arm)
  position_reference: antenna
  # hull draft (m below the waterline): the simulated shore is where the seabed is at
  # or above it; the transducers sit at the keel, so the same 0.3 m
  draft: 0.3

gnss_antenna:
  lever_arm: [0.0, 0.0, 0.0]  # the simulator measures the base_link origin

transducers:
  port:
    lever_arm: [0.0, 0.6, -0.3]
    draft: 0.3               # m below the waterline
    published_offset: 0.3    # sonar_node offsets[port]: already added to the range
    latency: 0.05            # s; the simulator's sonar_latency
    set_sound_speed: 1500.0  # m/s
    beam_width_deg: 8.0
    sigma_a: 0.03            # m, the simulator's sonar_noise
    sigma_b: 0.001           # the simulator's sonar_noise_b
    min_range: 0.3
    max_range: 100.0
  center:
    lever_arm: [0.0, 0.0, -0.3]
    draft: 0.3
    published_offset: 0.3
    latency: 0.05
    set_sound_speed: 1500.0
    beam_width_deg: 8.0
    sigma_a: 0.03
    sigma_b: 0.001
    min_range: 0.3
    max_range: 100.0
  stbd:
    lever_arm: [0.0, -0.6, -0.3]
    draft: 0.3
    published_offset: 0.3
    latency: 0.05
    set_sound_speed: 1500.0
    beam_width_deg: 8.0
    sigma_a: 0.03
    sigma_b: 0.001
    min_range: 0.3
    max_range: 100.0

# obstacle sensors (issue 17), SIMULATED mounts in base_link: [x, y, z (m), yaw (deg,
# CCW +)]. The 2-D lidar on the mast above the bow; the ultrasonic ring's eight sensors
# at the rail, index 0 = bow then clockwise seen from above (frames ultrasonic_<i>_link)
lidar:
  frame_id: lidar_link
  mount: [0.5, 0.0, 1.2, 0.0]
ultrasonic:
  frame_prefix: ultrasonic
  mounts:
    - [1.5, 0.0, 0.3, 0.0]      # 0 bow
    - [1.3, -0.9, 0.3, -45.0]   # 1 starboard bow
    - [0.0, -1.0, 0.3, -90.0]   # 2 starboard beam
    - [-1.3, -0.9, 0.3, -135.0] # 3 starboard quarter
    - [-1.5, 0.0, 0.3, 180.0]   # 4 stern
    - [-1.3, 0.9, 0.3, 135.0]   # 5 port quarter
    - [0.0, 1.0, 0.3, 90.0]     # 6 port beam
    - [1.3, 0.9, 0.3, 45.0]     # 7 port bow

# transducer sinkage with speed through the water (m, + down); the 3-DOF simulator has
# none
squat:
  speeds: [0.0, 2.0]
  values: [0.0, 0.0]

sound_speed:
  # The simulated sounders report geometric depth (no sound-speed error yet), so no
  # correction: 'set'. A real survey uses 'mtw' (the sounders' water temperature and
  # the salinity below, TEOS-10) or 'profile' (a cast, CSV depth_m,sound_speed_mps).
  source: set
  salinity_psu: 12.8         # Caspian Sea surface water
  profile_file: ""
  sigma_sound_speed: 0.5

water_level:
  datum: water level at survey time (simulated; no tide, no reduction)
  source: constant
  constant: 0.0
  gauge_file: ""
  sigma: 0.0                 # the simulated water level is exact

# a-priori budget (1 sigma) MATCHED TO THE SIMULATOR: it injects no draft, squat or heave
# error (a real boat's file carries its measured values, e.g. draft 0.02, squat 0.01,
# heave 0.02, water level 0.02 m), so those parts are 0 here and the reported TVU can be
# checked for calibration against the simulated seabed
budget:
  draft: 0.0
  squat: 0.0
  heave: 0.0
  latency: 0.005
  lever_arm: 0.01
  horizontal_position: 1.0
  heading: 0.01
