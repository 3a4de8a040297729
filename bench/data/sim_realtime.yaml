# bench/bench_graph.py: the sim profile (src/morvarid_bringup/profiles/sim.yaml) at
# real time without sim time. Every node runs on the system clock, the simulated hull
# (use_sim_time false) paces itself at speedup 1 and publishes no clock, so no node
# receives /clock ticks. Generated from sim.yaml; keep the two in step.
name: sim_realtime
description: 'bench variant of the sim profile at real time without sim time: no use_sim_time, so the
  simulated hull publishes no clock and no node wakes up for clock ticks; speedup fixed at 1'
use_sim_time: false
container: graph
nodes:
  sim_hull:
    package: morvarid_sim
    executable: sim_hull_node
    parameters:
    - morvarid_sim/config/sim_hull.yaml
    set:
      run_dir: $(run_dir)
      x0:
      - -20.0
      - -12.0
      yaw0: 0.4
      use_sim_time: false
      speedup: 1.0
  gnss:
    package: morvarid_drivers
    executable: gnss_node
    parameters:
    - morvarid_drivers/config/gnss.yaml
    set:
      port: $(run_dir)/dev/gnss
  compass:
    package: morvarid_drivers
    executable: compass_node
    parameters:
    - morvarid_drivers/config/compass.yaml
    set:
      port: $(run_dir)/dev/compass
  imu:
    package: morvarid_drivers
    executable: imu_node
    parameters:
    - morvarid_drivers/config/imu.yaml
    set:
      port: $(run_dir)/dev/imu
  sonar:
    package: morvarid_drivers
    executable: sonar_node
    parameters:
    - morvarid_drivers/config/sonar.yaml
    set:
      ports:
      - $(run_dir)/dev/sonar_port
      - $(run_dir)/dev/sonar_center
      - $(run_dir)/dev/sonar_stbd
  ekf:
    package: morvarid_ekf
    executable: ekf_node
    parameters:
    - morvarid_ekf/config/ekf.yaml
  planner:
    package: morvarid_guidance
    executable: planner_node
    parameters:
    - morvarid_guidance/config/planner.yaml
  guidance:
    package: morvarid_guidance
    executable: guidance_node
    parameters:
    - morvarid_guidance/config/guidance.yaml
    set:
      exit_when_complete: true
    on_exit: shutdown
  mixer:
    package: morvarid_guidance
    executable: mixer_node
    parameters:
    - morvarid_guidance/config/mixer.yaml
    set:
      cmd_topic: control/cmd_wrench
  mode_arbiter:
    package: morvarid_control
    executable: mode_arbiter_node
    parameters:
    - morvarid_control/config/mode_arbiter.yaml
  shore_link:
    package: morvarid_control
    executable: shore_link_node
    parameters:
    - morvarid_control/config/shore_link.yaml
  recorder:
    package: morvarid_bag
    executable: recorder_node
    set:
      output: $(run_dir)/bag
      simulated: true
options:
  mission:
    set:
    - planner.mission_file
    help: mission YAML (a path, or a name in morvarid_guidance/config/missions/)
  guidance:
    set:
    - guidance.algorithm
    choices:
    - search_ball
    - los
    - ilos
    - alos
    help: guidance law (default alos)
  current:
    set:
    - sim_hull.current_east
    - sim_hull.current_north
    split: ','
    type: float
    help: simulated water current E,N in m/s
  misalignment:
    set:
    - sim_hull.thruster_misalignment_deg
    type: float
    help: simulated thruster misalignment, deg (+ CCW)
  seed:
    set:
    - sim_hull.noise_seed
    - sim_hull.env_seed
    type: int
    help: seed of the simulated sensor noise and disturbances
  shore_port:
    set:
    - shore_link.port
    type: int
    help: TCP port of the shore link (default 7788)
