name: sim
description: simulated survey - simulated hull, the four real drivers on its ptys, EKF, planner, guidance, mixer, recorder
use_sim_time: true
nodes:
  sim_hull:
    package: morvarid_sim
    executable: sim_hull_node
    parameters: [morvarid_sim/config/sim_hull.yaml]
    set: {run_dir: $(run_dir)}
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
