name: boat
description: on the boat - the four drivers and the motor board on the real serial ports, EKF, planner, guidance, mixer, mode arbiter, shore link, bathy (live soundings, shallow-water alarm), obstacle tracking, recorder
use_sim_time: false
# Which nodes are critical to control (docs/interfaces.md, "Critical and non-critical
# nodes"): gnss, compass, imu, ekf, planner, guidance, mixer and mode_arbiter keep
# on_exit: fail - a death ends the run, the launcher stops every node and the thrust
# commands stop (the motor board's command time-out zeroes the thrusters); sonar too
# (no depths, no survey). Not critical: the recorder and the shore link (the arbiter's
# gui_timeout failsafe covers a lost link) restart, at most max_restarts times.
nodes:
  gnss:
    package: morvarid_drivers
    executable: gnss_node
    parameters: [morvarid_drivers/config/gnss.yaml, morvarid_bringup/config/boat_ports.yaml]
  compass:
    package: morvarid_drivers
    executable: compass_node
    parameters: [morvarid_drivers/config/compass.yaml, morvarid_bringup/config/boat_ports.yaml]
  imu:
    package: morvarid_drivers
    executable: imu_node
    parameters: [morvarid_drivers/config/imu.yaml, morvarid_bringup/config/boat_ports.yaml]
  sonar:
    package: morvarid_drivers
    executable: sonar_node
    parameters: [morvarid_drivers/config/sonar.yaml, morvarid_bringup/config/boat_ports.yaml]
  motor_board:
    package: morvarid_drivers
    executable: motor_board_node
    parameters: [morvarid_drivers/config/motor_board.yaml, morvarid_bringup/config/boat_ports.yaml]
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
  mixer:
    package: morvarid_guidance
    executable: mixer_node
    parameters: [morvarid_guidance/config/mixer.yaml]
    set: {cmd_topic: control/cmd_wrench}
  mode_arbiter:
    package: morvarid_control
    executable: mode_arbiter_node
    parameters: [morvarid_control/config/mode_arbiter.yaml]
    set: {auto_armed_at_start: false}
  shore_link:
    package: morvarid_control
    executable: shore_link_node
    parameters: [morvarid_control/config/shore_link.yaml]
    on_exit: restart          # not critical to control; the office reconnects
    max_restarts: 5
    restart_delay: 1.0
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
    # the lidar's and the ultrasonic ring's returns tracked in map on `obstacles`
    # (docs/design/obstacles.md); mounts from the vessel file
    on_exit: restart
    max_restarts: 5
    restart_delay: 1.0
  recorder:
    package: morvarid_bag
    executable: recorder_node
    # one .mcap file per 30 min: the MCAP writer holds a chunk index per closed chunk
    # (about 2.5 kB per second of log time) until its file is finished
    set: {output: $(run_dir)/bag, split_duration: 1800.0}
    on_exit: restart          # not critical: a restarted recorder adds a split to the bag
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
    on_exit: restart
    max_restarts: 5
    restart_delay: 1.0
options:
  foxglove:
    set: [foxglove.port]
    enables: foxglove
    const: 8765
    type: int
    help: serve the live graph to Foxglove/Lichtblick on ws://127.0.0.1:PORT (read-only; PORT default 8765)
