name: sim
description: simulated survey - simulated hull, the four real drivers on its ptys, EKF, planner, guidance, mixer, mode arbiter, shore link, recorder
use_sim_time: true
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
    set: {run_dir: $(run_dir), x0: [-20.0, -12.0], yaw0: 0.4, clock_rate: 50.0}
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
  recorder:
    package: morvarid_bringup
    executable: recorder_node
    # one .mcap file per 30 min of sim time: the MCAP writer holds a chunk index per
    # closed chunk (about 2.5 kB per second of log time) until its file is finished
    set: {output: $(run_dir)/bag, simulated: true, split_duration: 1800.0}
options:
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
  seed:
    set: [sim_hull.noise_seed, sim_hull.env_seed]
    type: int
    help: seed of the simulated sensor noise and disturbances
  shore_port:
    set: [shore_link.port]
    type: int
    help: TCP port of the shore link (default 7788)
  speedup:
    set: [sim_hull.speedup]
    type: float
    help: sim time per wall-clock second (default 1)
