name: sim
description: simulated survey - simulated hull, the four real drivers and the motor board on its ptys, EKF, planner, guidance, mixer, mode arbiter, shore link, bathy (live soundings, shallow-water alarm), obstacle tracking with --obstacles, recorder
use_sim_time: true
# Critical to control as on the boat (boat.yaml, docs/interfaces.md): every node but
# the recorder fails the run when it dies. The recorder's on_exit: restart works with
# --isolated (its own process); in the container a death ends the container, so the
# run (a container restarts only when all of its nodes restart).
# all nodes in one process (morvarid_container): about half the CPU of one process per
# node (bench/bench_graph.py); --isolated gives each its own process again
container: graph
nodes:
  sim_hull:
    package: morvarid_sim
    executable: sim_hull_node
    parameters: [morvarid_sim/config/sim_hull.yaml]
    # clock at 50 Hz of sim time (the IMU rate) rather than 100: each of the twelve
    # Python nodes with use_sim_time receives every tick
    set: {run_dir: $(run_dir), x0: [-20.0, -12.0], yaw0: 0.4, clock_rate: 50.0,
          thrust_source: board}
  gnss:
    package: morvarid_drivers
    executable: gnss_node
    parameters: [morvarid_drivers/config/gnss.yaml]
    set: {port: $(run_dir)/dev/gnss}
  compass:
    package: morvarid_drivers
    executable: compass_node
    parameters: [morvarid_drivers/config/compass.yaml]
    set: {port: $(run_dir)/dev/compass}
  imu:
    package: morvarid_drivers
    executable: imu_node
    parameters: [morvarid_drivers/config/imu.yaml]
    set: {port: $(run_dir)/dev/imu}
  sonar:
    package: morvarid_drivers
    executable: sonar_node
    parameters: [morvarid_drivers/config/sonar.yaml]
    set:
      ports: [$(run_dir)/dev/sonar_port, $(run_dir)/dev/sonar_center, $(run_dir)/dev/sonar_stbd]
  # the thrust goes through the simulated motor board on its pty, as on the boat
  motor_board:
    package: morvarid_drivers
    executable: motor_board_node
    parameters: [morvarid_drivers/config/motor_board.yaml]
    set: {port: $(run_dir)/dev/board, battery_location: simulated pack (simulated board)}
  ekf:
    package: morvarid_ekf
    executable: ekf_node
    parameters: [morvarid_ekf/config/ekf.yaml]
  planner:
    package: morvarid_guidance
    executable: planner_node
    parameters: [morvarid_guidance/config/planner.yaml]
  guidance:
    package: morvarid_guidance
    executable: guidance_node
    parameters: [morvarid_guidance/config/guidance.yaml]
    set: {exit_when_complete: true}
    on_exit: shutdown
  mixer:
    package: morvarid_guidance
    executable: mixer_node
    parameters: [morvarid_guidance/config/mixer.yaml]
    set: {cmd_topic: control/cmd_wrench}
  mode_arbiter:
    package: morvarid_control
    executable: mode_arbiter_node
    parameters: [morvarid_control/config/mode_arbiter.yaml]
  shore_link:
    package: morvarid_control
    executable: shore_link_node
    parameters: [morvarid_control/config/shore_link.yaml]
    # a free port and a secret of this run's own, both in $(run_dir)/shore.json, so that
    # simulated runs side by side never collide and `morvarid shore RUN_DIR` connects
    # simulated: telemetry says so and the console shows SIMULATED
    set: {port: 0, generate_secret: true, info_file: $(run_dir)/shore.json, simulated: true}
  bathy:
    package: morvarid_bathy
    executable: bathy_node
    # the survey chain live: soundings, a coarse depth grid, the shallow-water alarm
    # (the mode arbiter's failsafe); not critical to control
    on_exit: restart
    max_restarts: 5
    restart_delay: 1.0
  obstacles:
    package: morvarid_obstacles
    executable: obstacle_node
    # started by --obstacles FILE: the simulated lidar and ultrasonic ring see the file's
    # obstacles and the shore; this node tracks them on `obstacles` (docs/design/obstacles.md)
    optional: true
    on_exit: restart
    max_restarts: 5
    restart_delay: 1.0
  recorder:
    package: morvarid_bag
    executable: recorder_node
    # one .mcap file per 30 min of sim time: the MCAP writer holds a chunk index per
    # closed chunk (about 2.5 kB per second of log time) until its file is finished
    set: {output: $(run_dir)/bag, simulated: true, split_duration: 1800.0}
    on_exit: restart          # not critical (with --isolated: a new split after a restart)
    max_restarts: 5
    restart_delay: 0.1
  foxglove:
    package: morvarid_foxglove
    executable: foxglove_node
    parameters: [morvarid_foxglove/config/foxglove.yaml]
    # started by --foxglove [PORT] only: the live graph for Foxglove / Lichtblick,
    # read-only, on loopback; a process of its own and not critical to control
    optional: true
    container: ""
    set: {simulated: true}
    on_exit: restart
    max_restarts: 5
    restart_delay: 1.0
options:
  obstacles:
    set: [sim_hull.obstacles_file]
    enables: obstacles
    help: obstacle file (YAML circles and polygons, docs/design/obstacles.md; a path, or a name in morvarid_sim/config/ such as obstacles_demo.yaml) the simulated lidar and ultrasonic ring see, with obstacle_node tracking them
  foxglove:
    set: [foxglove.port]
    enables: foxglove
    const: 8765
    type: int
    help: serve the live graph to Foxglove/Lichtblick on ws://127.0.0.1:PORT (read-only; PORT default 8765)
  mission:
    set: [planner.mission_file]
    help: mission YAML (a path, or a name in morvarid_guidance/config/missions/)
  guidance:
    set: [guidance.algorithm]
    choices: [search_ball, los, ilos, alos]
    help: guidance law (default alos)
  current:
    set: [sim_hull.current_east, sim_hull.current_north]
    split: ","
    type: float
    help: simulated water current E,N in m/s
  misalignment:
    set: [sim_hull.thruster_misalignment_deg]
    type: float
    help: simulated thruster misalignment, deg (+ CCW)
  hull:
    set: [sim_hull.hull, ekf.hull]
    help: hull of the simulated water and the EKF, a name or an absolute hull.yaml path (morvarid identify)
  seed:
    set: [sim_hull.noise_seed, sim_hull.env_seed]
    type: int
    help: seed of the simulated sensor noise and disturbances
  shore_port:
    set: [shore_link.port]
    type: int
    help: TCP port of the shore link (default a free one, written to RUN_DIR/shore.json)
  speedup:
    set: [sim_hull.speedup]
    type: float
    help: sim time per wall-clock second (default 1)
